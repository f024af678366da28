"""Inverse kinematics on the MuJoCo model: joint angles that put the tool centre point at a
position with the tool pointing along a direction (damped least squares, joint limits)."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from audio_vla_sim.errors import SimError
from piper_driver.limits import ARM_JOINTS, JOINT_NAMES, PIPER_LOWER, PIPER_UPPER


class IkError(SimError):
    """No joint angles within the limits reach the asked pose."""


def solve(model: mujoco.MjModel, target: Sequence[float], pointing: Sequence[float],
          seed: Sequence[float], *, site: str = "tcp", yaw_axis: Sequence[float] | None = None,
          tolerance: float = 1e-3, tilt_tolerance: float = 0.2,
          iterations: int = 400) -> tuple[float, ...]:
    """Six joint angles with ``site`` within ``tolerance`` m of ``target`` and the hand's z axis
    within ``tilt_tolerance`` rad of ``pointing`` (and its x axis along ``yaw_axis`` when
    given), starting from ``seed``; the closest solution found within those bounds."""
    data = mujoco.MjData(model)
    qadr = [model.joint(n).qposadr[0] for n in JOINT_NAMES[:ARM_JOINTS]]
    dadr = [model.joint(n).dofadr[0] for n in JOINT_NAMES[:ARM_JOINTS]]
    sid = model.site(site).id
    q = np.array(seed[:ARM_JOINTS], dtype=float)
    lo, hi = np.array(PIPER_LOWER[:ARM_JOINTS]), np.array(PIPER_UPPER[:ARM_JOINTS])
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    z_goal = np.asarray(pointing, dtype=float) / np.linalg.norm(pointing)
    x_goal = None if yaw_axis is None else np.asarray(yaw_axis, float) / np.linalg.norm(yaw_axis)
    err, best = np.inf, None
    for _ in range(iterations):
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        rot = data.site_xmat[sid].reshape(3, 3)
        e_pos = np.asarray(target) - data.site_xpos[sid]
        e_rot = np.cross(rot[:, 2], z_goal)
        if x_goal is not None:
            e_rot = e_rot + np.cross(rot[:, 0], x_goal)
        e = np.concatenate([e_pos, 0.3 * e_rot])
        pos_err, tilt = float(np.linalg.norm(e_pos)), float(np.linalg.norm(e_rot))
        err = pos_err + 0.05 * tilt
        if pos_err < tolerance and tilt < tilt_tolerance and (best is None or err < best[0]):
            best = (err, tuple(float(v) for v in q))
            if tilt < 0.01:
                break
        mujoco.mj_jacSite(model, data, jp, jr, sid)
        jac = np.vstack([jp[:, dadr], 0.3 * jr[:, dadr]])
        dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), e)
        q = np.clip(q + np.clip(dq, -0.2, 0.2), lo, hi)
    if best is not None:
        return best[1]
    raise IkError(f"no joint angles reach {tuple(round(float(v), 3) for v in target)} "
                  f"pointing {tuple(round(float(v), 2) for v in z_goal)} (residual {err:.4f})")
