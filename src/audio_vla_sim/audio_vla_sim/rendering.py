"""Offscreen rendering of the workcell's cameras into RGB arrays (MuJoCo's OpenGL renderer).

One GL context renders every camera; it is created where the renderer is built (so a missing
backend is an error at start) and made current in whichever thread calls ``render``. Each
camera has its own scene, filled under the world's lock (a copy of the state) and drawn outside
it, so physics never waits for pixels.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from audio_vla_sim.errors import RenderBackendError
from audio_vla_sim.gl import check_backend, install_hint
from audio_vla_sim.world import Workcell


class CameraRenderer:
    def __init__(self, world: Workcell, cameras: Sequence[str], height: int, width: int) -> None:
        backend = check_backend()
        m = world.model
        if width > m.vis.global_.offwidth or height > m.vis.global_.offheight:
            raise RenderBackendError(
                f"camera size {width}x{height} exceeds the model's offscreen buffer "
                f"{m.vis.global_.offwidth}x{m.vis.global_.offheight}")
        for name in cameras:
            if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, name) < 0:
                raise RenderBackendError(f"the workcell has no camera '{name}'")
        try:
            self._gl = mujoco.GLContext(width, height)
            self._gl.make_current()
            self._ctx = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100)
        except Exception as e:  # the backend's own errors: ImportError, RuntimeError, GLError
            raise RenderBackendError(
                f"cannot create an OpenGL context with MUJOCO_GL={backend}: {e}; "
                f"{install_hint(backend)}") from e
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        self.world = world
        self.height, self.width = height, width
        self.cameras = tuple(cameras)
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self._views = {}
        for name in cameras:
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = m.camera(name).id
            self._views[name] = (cam, mujoco.MjvScene(m, maxgeom=m.ngeom + 100))
        self._uploaded_version = -1
        self._closed = False
        self.frames = 0

    def render(self) -> tuple[float, dict[str, np.ndarray]]:
        """Simulated time of the state shown and one height x width x 3 uint8 image per camera."""
        w, m = self.world, self.world.model
        self._gl.make_current()
        with w.lock:
            t = w.time
            changed = w.refresh_texture() or self._uploaded_version != w.texture_version
            for cam, scene in self._views.values():
                mujoco.mjv_updateScene(m, w.data, self._option, self._perturb, cam,
                                       mujoco.mjtCatBit.mjCAT_ALL, scene)
        if changed:
            mujoco.mjr_uploadTexture(m, self._ctx, w.texture_id)
            self._uploaded_version = w.texture_version
        images = {}
        for name, (_, scene) in self._views.items():
            mujoco.mjr_render(self._rect, scene, self._ctx)
            rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
            mujoco.mjr_readPixels(rgb, None, self._rect, self._ctx)
            images[name] = np.flipud(rgb)
        self.frames += 1
        return t, images

    def close(self) -> None:
        """Free the GL resources; safe to call twice (from the thread that rendered last)."""
        if self._closed:
            return
        self._closed = True
        self._gl.make_current()
        self._ctx.free()
        self._gl.free()

    def __enter__(self) -> CameraRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def project(world: Workcell, camera: str, points: np.ndarray, height: int,
            width: int) -> np.ndarray:
    """World points (N x 3) -> pixel coordinates (N x 2, x right, y down) in ``camera``'s
    ``width`` x ``height`` image (pinhole model of MuJoCo's fixed camera, square pixels)."""
    m, d = world.model, world.data
    cam = m.camera(camera).id
    with world.lock:
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        pos, rot = d.cam_xpos[cam].copy(), d.cam_xmat[cam].reshape(3, 3).copy()
    local = (np.asarray(points, dtype=float) - pos) @ rot  # camera frame: x right, y up, -z view
    f = 0.5 * height / np.tan(np.radians(m.cam_fovy[cam]) / 2)
    x = width / 2 + f * local[:, 0] / -local[:, 2]
    y = height / 2 - f * local[:, 1] / -local[:, 2]
    return np.stack([x, y], axis=1)
