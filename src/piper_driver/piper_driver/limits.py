"""Joint names and limits of the Piper (6 revolute joints in rad, gripper stroke in m)."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

JOINT_NAMES: tuple[str, ...] = (
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "gripper")
ARM_JOINTS = 6
DOF = len(JOINT_NAMES)

# Hardware limits from the vendor's documentation (rad; gripper in m).
PIPER_LOWER: tuple[float, ...] = (-2.618, 0.0, -2.967, -1.745, -1.22, -2.094, 0.0)
PIPER_UPPER: tuple[float, ...] = (2.618, 3.14, 0.0, 1.745, 1.22, 2.094, 0.07)

# Conservative default speed limits (rad/s; gripper m/s) the executor enforces on every target.
DEFAULT_MAX_SPEED: tuple[float, ...] = (1.5, 1.5, 1.5, 2.0, 2.0, 2.0, 0.1)


@dataclass(frozen=True)
class JointLimits:
    """Lower/upper position limit per joint; may be tighter than, never wider than, the arm's."""

    lower: tuple[float, ...] = PIPER_LOWER
    upper: tuple[float, ...] = PIPER_UPPER

    def __post_init__(self) -> None:
        if len(self.lower) != DOF or len(self.upper) != DOF:
            raise ValueError(f"joint limits need {DOF} values each ({', '.join(JOINT_NAMES)}), "
                             f"got {len(self.lower)} lower and {len(self.upper)} upper")
        for name, lo, hi, hw_lo, hw_hi in zip(JOINT_NAMES, self.lower, self.upper, PIPER_LOWER,
                                              PIPER_UPPER, strict=True):
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                raise ValueError(f"{name}: limits [{lo}, {hi}] are not a finite, ordered range")
            if lo < hw_lo or hi > hw_hi:
                raise ValueError(f"{name}: limits [{lo}, {hi}] are wider than the arm's "
                                 f"[{hw_lo}, {hw_hi}]")

    def clamp(self, values: Sequence[float]) -> tuple[tuple[float, ...], int]:
        """Values pushed inside the limits, and how many of them had to move."""
        out = tuple(min(max(v, lo), hi) for v, lo, hi in zip(values, self.lower, self.upper,
                                                             strict=True))
        return out, sum(a != b for a, b in zip(out, values, strict=True))


def name_index(names: Sequence[str]) -> list[int]:
    """Message joint names -> indices into ``JOINT_NAMES``; raises ValueError naming the problem."""
    index = {n: i for i, n in enumerate(JOINT_NAMES)}
    unknown = [n for n in names if n not in index]
    if unknown:
        raise ValueError(f"unknown joint name(s) {unknown}; expected names from "
                         f"{list(JOINT_NAMES)}")
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate joint names in {list(names)}")
    return [index[n] for n in names]
