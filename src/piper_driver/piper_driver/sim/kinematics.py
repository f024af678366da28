"""Forward kinematics of the Piper from its published modified-DH table (for 0x2A2-0x2A4)."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

# Modified (Craig) DH parameters; lengths in m, joint offsets in rad (current firmware table).
_A = (0.0, 0.0, 0.28503, -0.02198, 0.0, 0.0)
_ALPHA = (0.0, -math.pi / 2, 0.0, math.pi / 2, -math.pi / 2, math.pi / 2)
_OFFSET = (0.0, math.radians(-172.22), math.radians(-102.78), 0.0, 0.0, 0.0)
_D = (0.123, 0.0, 0.0, 0.25075, 0.0, 0.091)


class MdhLink(NamedTuple):
    """One row of the modified-DH table: frame i from frame i-1 is
    RotX(alpha) * TransX(a) * RotZ(offset + q) * TransZ(d)."""

    alpha: float
    a: float
    offset: float
    d: float


# The table as rows, for consumers that build a model of the arm (the MuJoCo workcell).
MDH_TABLE: tuple[MdhLink, ...] = tuple(
    MdhLink(*row) for row in zip(_ALPHA, _A, _OFFSET, _D, strict=True))


def _link(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0.0, a],
                     [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d],
                     [0.0, 0.0, 0.0, 1.0]])


def end_pose(joints: Sequence[float]) -> tuple[float, float, float, float, float, float]:
    """Flange pose (x, y, z in m; roll, pitch, yaw in rad, Z-Y-X convention) for 6 joint angles."""
    t = np.eye(4)
    for alpha, a, offset, d, q in zip(_ALPHA, _A, _OFFSET, _D, joints, strict=False):
        t = t @ _link(alpha, a, q + offset, d)
    r = t[:3, :3]
    if abs(r[2, 0]) > 1.0 - 1e-4:  # gimbal lock: pitch is +-90 deg, the rest goes into roll
        sign = -1.0 if r[2, 0] > 0 else 1.0
        roll, pitch, yaw = sign * math.atan2(r[0, 1], r[1, 1]), sign * math.pi / 2, 0.0
    else:
        pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
        roll, yaw = math.atan2(r[2, 1], r[2, 2]), math.atan2(r[1, 0], r[0, 0])
    return float(t[0, 3]), float(t[1, 3]), float(t[2, 3]), roll, pitch, yaw
