"""Which offscreen OpenGL backend MuJoCo renders with, and a clear error when it is missing.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported: ``egl`` (GPU, headless),
``osmesa`` (CPU software rendering), ``glfw`` (needs a display).
"""

from __future__ import annotations

import ctypes.util
import glob
import os

from audio_vla_sim.errors import RenderBackendError

BACKENDS = ("egl", "osmesa", "glfw")
# The shared library each backend loads, and what provides it on Debian/Ubuntu.
_LIBRARY = {"egl": "EGL", "osmesa": "OSMesa", "glfw": "glfw"}
_INSTALL = {
    "egl": "install libegl1 and the GPU's OpenGL driver (NVIDIA: libnvidia-gl-*), "
    "or use MUJOCO_GL=osmesa (apt-get install libosmesa6) to render on the CPU",
    "osmesa": "install it with: apt-get install libosmesa6 (or use MUJOCO_GL=egl on a GPU)",
    "glfw": "glfw needs a display; on a headless machine use MUJOCO_GL=osmesa "
    "(apt-get install libosmesa6) or MUJOCO_GL=egl (GPU)",
}


def _gpu_visible() -> bool:
    return bool(glob.glob("/dev/nvidia[0-9]*") or glob.glob("/dev/dri/renderD*"))


def default_backend() -> str:
    """EGL where a GPU and libEGL exist, else OSMesa."""
    if _gpu_visible() and ctypes.util.find_library("EGL"):
        return "egl"
    return "osmesa"


def select_default_backend() -> str:
    """Set ``MUJOCO_GL`` (and the matching ``PYOPENGL_PLATFORM``) unless the user has."""
    backend = os.environ.setdefault("MUJOCO_GL", default_backend()).lower()
    if backend in ("egl", "osmesa"):
        os.environ.setdefault("PYOPENGL_PLATFORM", backend)
    return backend


def check_backend(backend: str | None = None) -> str:
    """The backend in use; ``RenderBackendError`` naming what to install when it cannot work."""
    backend = (backend or os.environ.get("MUJOCO_GL", "")).lower().strip()
    if backend not in BACKENDS:
        raise RenderBackendError(
            f"MUJOCO_GL={backend!r} is not an offscreen backend this simulator supports; "
            f"use one of {', '.join(BACKENDS)} (osmesa: CPU, egl: GPU)")
    if not ctypes.util.find_library(_LIBRARY[backend]) and backend != "glfw":
        raise RenderBackendError(
            f"MUJOCO_GL={backend} but lib{_LIBRARY[backend]} is not installed; {_INSTALL[backend]}")
    if backend == "glfw" and not os.environ.get("DISPLAY"):
        raise RenderBackendError(f"MUJOCO_GL=glfw but DISPLAY is not set; {_INSTALL['glfw']}")
    return backend


def install_hint(backend: str) -> str:
    return _INSTALL.get(backend, _INSTALL["osmesa"])
