"""A scripted expert for EAWM and S5GO that plays the teleop leader arm.

It speaks the leader protocol of ``piper_driver.sim.leader`` (joint and gripper control frames
at the feedback rate, which a follower arm obeys and the driver's teleop observer records as
action labels). The motion is planned once, in joint space, by inverse kinematics on the
workcell model: waypoints every 2 cm along each path, smooth-stepped between, looping.

EAWM: lower the eraser onto the board and wipe rows across the marked area, pressing 2 mm into
the board (a few newtons through the servos), lift, go home.
S5GO: pull the tilted measuring spoon through the oats, turn it upright under them, lift them
out of the bowl (the scale weighs the bowl, so what leaves it is progress) and carry them over
the container, go home.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from audio_vla_sim import ik
from audio_vla_sim.layout import Layout
from audio_vla_sim.world import HOME
from piper_driver.sim.leader import LeaderConfig, ScriptedLeader

Waypoint = tuple[tuple[float, ...], float]  # 7 joint values, seconds to reach them
_DOWN = (0.0, 0.0, -1.0)


def _solve(model: mujoco.MjModel, target: Sequence[float], pointing: Sequence[float],
           seed: Sequence[float]) -> tuple[float, ...]:
    """IK from ``seed``, else from poses facing the target with the elbow up (j5 is the joint
    that runs out of range first when the tool points down)."""
    yaw = math.atan2(target[1], target[0])
    seeds = [tuple(seed[:6])] + [(yaw, j2, -1.3, 0.0, 1.0, 0.0) for j2 in (1.7, 2.0, 1.4)]
    for i, s in enumerate(seeds):
        try:
            return ik.solve(model, target, pointing, s)
        except ik.IkError:
            if i == len(seeds) - 1:
                raise
    raise AssertionError("unreachable")


def _smooth(a: float) -> float:
    return a * a * (3.0 - 2.0 * a)


class ScriptedExpert(ScriptedLeader):
    def __init__(self, waypoints: Sequence[Waypoint], *, gripper_effort: float = 1.0) -> None:
        if not waypoints:
            raise ValueError("an expert needs at least one waypoint")
        super().__init__(LeaderConfig(period_s=sum(d for _, d in waypoints) or 1.0,
                                      gripper_effort=gripper_effort))
        self.waypoints = [(tuple(q), float(d)) for q, d in waypoints]
        self._ends = np.cumsum([d for _, d in self.waypoints])

    def position(self, t: float) -> tuple[float, ...]:
        t = t % self._ends[-1]
        k = int(np.searchsorted(self._ends, t, side="right"))
        k = min(k, len(self.waypoints) - 1)
        start = self.waypoints[k - 1][0] if k else self.waypoints[-1][0]
        goal, duration = self.waypoints[k]
        a = _smooth(min(1.0, (t - (self._ends[k] - duration)) / max(duration, 1e-6)))
        return tuple(s + a * (g - s) for s, g in zip(start, goal, strict=True))


def _path(model: mujoco.MjModel, points: Sequence[Sequence[float]], seed: Sequence[float],
          speed_mps: float, pointing: Sequence[float] = _DOWN,
          gripper: float = 0.0) -> list[Waypoint]:
    """Waypoints every 2 cm along a polyline of tool-centre positions."""
    out: list[Waypoint] = []
    q = tuple(seed[:6])
    for a, b in zip(points, points[1:], strict=False):
        length = math.dist(a, b)
        n = max(1, math.ceil(length / 0.02))
        for i in range(1, n + 1):
            p = np.asarray(a) + (np.asarray(b) - np.asarray(a)) * i / n
            q = _solve(model, p, pointing, q)
            out.append(((*q, gripper), length / n / speed_mps))
    return out


def plan_eawm(model: mujoco.MjModel, layout: Layout, speed: float = 1.0) -> list[Waypoint]:
    (cx, cy), (sx, sy), top = layout.board_center, layout.board_size, layout.board_top
    x0, x1 = cx - sx * 0.27, cx + sx * 0.27
    y0, y1 = cy - sy * 0.33, cy + sy * 0.33
    press, clear = top - 0.002, top + 0.05
    above = _solve(model, (x0, y0, clear), _DOWN, HOME)
    plan: list[Waypoint] = [((*above, 0.0), 2.0 / speed)]
    points = [(x0, y0, clear), (x0, y0, press)]
    rows = max(2, math.ceil((x1 - x0) / (2 * layout.eraser_half[0] * 0.8)) + 1)
    for r in range(rows):
        x = x0 + (x1 - x0) * r / (rows - 1)
        ys = (y0, y1) if r % 2 == 0 else (y1, y0)
        points += [(x, ys[0], press), (x, ys[1], press)]
    points.append((points[-1][0], points[-1][1], clear))
    plan += _path(model, points, above, 0.12 * speed)
    plan.append((HOME, 2.0 / speed))
    return plan


def _pointing(toward: Sequence[float], tilt: float) -> tuple[float, float, float]:
    """Down, tilted by ``tilt`` rad toward the horizontal direction ``toward``."""
    return (toward[0] * math.sin(tilt), toward[1] * math.sin(tilt), -math.cos(tilt))


def plan_s5go(model: mujoco.MjModel, layout: Layout, speed: float = 1.0) -> list[Waypoint]:
    """Scoop by pulling: the spoon's opening faces the hand, so with the tool tilted 45 degrees
    against the pull the opening leads and the oats roll in; turning the tool upright then
    closes it under them. Lift and carry slowly (12 mm oats in a 14 mm cup roll out at
    0.12 m/s), over the container. The Piper's wrist cannot point the spoon above the
    horizontal there, so it does not pour; the oats drop in as the arm swings home."""
    (bx, by), floor = layout.bowl_center, layout.scale_top + 0.004
    reach = 0.02  # the spoon cup's bottom lies this far beyond the tool centre
    clear = layout.scale_top + layout.bowl_height + reach + 0.03
    r = layout.bowl_radius - layout.spoon_radius - 0.004
    pull, tilt = (0.0, 1.0), 0.8  # toward +y, across the bowl

    def tool_centre(x: float, y: float, bottom: float, pointing) -> tuple[float, float, float]:
        n = np.asarray(pointing) / np.linalg.norm(pointing)
        return (x - reach * n[0], y - reach * n[1], bottom - reach * n[2])

    start = (bx - pull[0] * r, by - pull[1] * r)
    end = (bx + pull[0] * r * 0.6, by + pull[1] * r * 0.6)
    tilted = _pointing((-pull[0], -pull[1]), tilt)
    entry = tool_centre(*start, clear, tilted)
    above = _solve(model, entry, tilted, HOME)
    plan: list[Waypoint] = [((*above, 0.0), 2.0 / speed)]
    plan += _path(model, [entry, tool_centre(*start, floor, tilted),
                          tool_centre(*end, floor, tilted)], above, 0.05 * speed, tilted)
    q = plan[-1][0][:6]
    for k in range(1, 9):  # upright, rising 1 cm
        pointing = _pointing((-pull[0], -pull[1]), tilt * (1 - k / 8))
        q = _solve(model, tool_centre(*end, floor + 0.01 * k / 8, pointing), pointing, q)
        plan.append(((*q, 0.0), 0.15 / speed))
    plan.append(((*q, 0.0), 0.5 / speed))
    top = tool_centre(*end, clear, _DOWN)
    plan += _path(model, [tool_centre(*end, floor + 0.01, _DOWN), top], q, 0.02 * speed)
    cx, cy = layout.cup_center
    plan += _path(model, [top, (cx, cy, clear)], plan[-1][0], 0.04 * speed)
    plan.append((plan[-1][0], 1.0 / speed))
    plan.append((HOME, 2.5 / speed))
    return plan


PLANNERS = {"EAWM": plan_eawm, "S5GO": plan_s5go}


def expert_for(task: str, model: mujoco.MjModel, layout: Layout,
               speed: float = 1.0) -> ScriptedExpert:
    return ScriptedExpert(PLANNERS[task](model, layout, speed))
