"""The offscreen backend: a default that works, and one-line errors naming what to install."""

from __future__ import annotations

import pytest

from audio_vla_sim import gl
from audio_vla_sim.errors import RenderBackendError


def test_default_is_osmesa_without_a_gpu(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setattr(gl, "_gpu_visible", lambda: False)
    assert gl.default_backend() == "osmesa"


@pytest.mark.parametrize(("backend", "message"), [
    ("osmesa", r"MUJOCO_GL=osmesa but libOSMesa is not installed; .*apt-get install libosmesa6"),
    ("egl", r"MUJOCO_GL=egl but libEGL is not installed; install libegl1"),
    ("vulkan", r"MUJOCO_GL='vulkan' is not an offscreen backend .*osmesa: CPU, egl: GPU"),
])
def test_missing_backend_library_is_named(monkeypatch: pytest.MonkeyPatch, backend, message):
    monkeypatch.setattr(gl.ctypes.util, "find_library", lambda name: None)
    with pytest.raises(RenderBackendError, match=message):
        gl.check_backend(backend)


def test_glfw_without_a_display_points_to_the_offscreen_backends(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(RenderBackendError, match=r"DISPLAY is not set; .*MUJOCO_GL=osmesa"):
        gl.check_backend("glfw")
