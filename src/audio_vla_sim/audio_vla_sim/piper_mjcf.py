"""MJCF of the AgileX Piper from its public modified-DH table and joint limits.

The body chain follows ``piper_driver.sim.kinematics.MDH_TABLE`` exactly (frame i from frame i-1
is RotX(alpha) TransX(a) RotZ(offset + q) TransZ(d)), so the flange pose MuJoCo computes is the
one the simulated arm reports in 0x2A2-0x2A4, and the joint ranges are ``piper_driver.limits``.
Links are capsules between successive frame origins plus a housing per joint; the two-finger
gripper has one slide joint per finger, each travelling half the stroke. Masses are plausible
(the arm is about 4 kg), not the vendor's inertial data, and every arm body is gravity
compensated: the servos hold the arm as the real one's firmware does.
"""

from __future__ import annotations

import math

import numpy as np

from piper_driver.limits import ARM_JOINTS, JOINT_NAMES, PIPER_LOWER, PIPER_UPPER
from piper_driver.sim.kinematics import MDH_TABLE

FINGER_JOINTS = ("finger_left", "finger_right")
HAND_LENGTH = 0.085  # flange to finger tips (m)
TCP_OFFSET = 0.10  # flange to the tool centre point between the finger tips (m)
FINGER_STROKE = PIPER_UPPER[-1] / 2.0  # each finger travels half the gripper's stroke

# Position servo stiffness (N*m/rad) and damping per joint; fingers in N/m.
_KP = (900.0, 1200.0, 900.0, 250.0, 250.0, 150.0)
_KV = (40.0, 50.0, 40.0, 8.0, 8.0, 5.0)
_LINK_RADIUS = (0.045, 0.04, 0.035, 0.03, 0.03, 0.03)
_LINK_MASS = (0.9, 1.1, 0.8, 0.4, 0.35, 0.3)


def _vec(v) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _frame_offset(alpha: float, a: float, offset: float, d: float) -> tuple[np.ndarray, str]:
    """Body position and quaternion (w x y z) of frame i in frame i-1 at q = 0."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    pos = np.array([a, -sa * d, ca * d])
    # Rotation RotX(alpha) * RotZ(offset) as a quaternion product.
    qx = np.array([math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0])
    qz = np.array([math.cos(offset / 2), 0.0, 0.0, math.sin(offset / 2)])
    w1, x1, y1, z1 = qx
    w2, x2, y2, z2 = qz
    quat = (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)
    return pos, _vec(quat)


def defaults() -> str:
    """Default classes: ``arm`` geoms collide with the world and objects but not each other."""
    return """
    <default class="arm">
      <geom contype="2" conaffinity="1" rgba="0.82 0.83 0.85 1" friction="0.9 0.01 0.001"/>
      <joint damping="0.5" armature="0.05"/>
    </default>
    <default class="arm_dark">
      <geom contype="2" conaffinity="1" rgba="0.15 0.15 0.17 1" friction="1.2 0.02 0.001"/>
    </default>"""


def arm_body(tool: str = "") -> str:
    """The worldbody XML of the arm, base at the world origin; ``tool`` is XML placed in the
    hand (a rigidly held tool)."""
    rows = list(MDH_TABLE)
    offsets = [_frame_offset(*row) for row in rows]
    parts = ['<body name="base" childclass="arm">',
             '<geom name="base" type="cylinder" size="0.06 0.0615" pos="0 0 0.0615" '
             'class="arm_dark" mass="1.5"/>']
    closing = ["</body>"]
    for i in range(ARM_JOINTS):
        pos, quat = offsets[i]
        lo, hi = PIPER_LOWER[i], PIPER_UPPER[i]
        name = JOINT_NAMES[i]
        parts.append(f'<body name="link{i + 1}" pos="{_vec(pos)}" quat="{quat}" gravcomp="1">')
        parts.append(f'<joint name="{name}" type="hinge" axis="0 0 1" range="{lo} {hi}"/>')
        r = _LINK_RADIUS[i]
        mass = _LINK_MASS[i]
        parts.append(f'<geom name="{name}_housing" type="cylinder" size="{r} {r * 0.9:.4f}" '
                     f'class="arm_dark" mass="{mass * 0.4:.3f}"/>')
        child = offsets[i + 1][0] if i + 1 < ARM_JOINTS else None
        if child is not None and np.linalg.norm(child) > 1e-6:
            parts.append(f'<geom name="link{i + 1}" type="capsule" size="{r * 0.8:.4f}" '
                         f'fromto="0 0 0 {_vec(child)}" mass="{mass * 0.6:.3f}"/>')
        closing.append("</body>")
    parts.append(_hand(tool))
    return "\n".join(parts + closing[::-1])


def _hand(tool: str) -> str:
    """Gripper at the flange (frame 6), pointing along +z; fingers slide along +-x."""
    return f"""
<body name="hand" gravcomp="1">
  <geom name="hand" type="box" size="0.045 0.022 0.02" pos="0 0 0.02" class="arm_dark"
        mass="0.3"/>
  <camera name="wrist" pos="0 -0.05 0.03" xyaxes="1 0 0 0 -0.94 0.34" fovy="75"/>
  <site name="tcp" pos="0 0 {TCP_OFFSET}" size="0.005"/>
  <body name="finger_left" pos="0.004 0 0.04" gravcomp="1">
    <joint name="finger_left" type="slide" axis="1 0 0" range="0 {FINGER_STROKE}"
           damping="5" armature="0.01"/>
    <geom name="finger_left" type="box" size="0.004 0.012 0.0225" pos="0.004 0 0.0225"
          class="arm_dark" mass="0.05"/>
  </body>
  <body name="finger_right" pos="-0.004 0 0.04" gravcomp="1">
    <joint name="finger_right" type="slide" axis="-1 0 0" range="0 {FINGER_STROKE}"
           damping="5" armature="0.01"/>
    <geom name="finger_right" type="box" size="0.004 0.012 0.0225" pos="-0.004 0 0.0225"
          class="arm_dark" mass="0.05"/>
  </body>
  {tool}
</body>"""


def actuators() -> str:
    """Position servos on the six joints and the two fingers."""
    lines = []
    for i in range(ARM_JOINTS):
        name = JOINT_NAMES[i]
        lines.append(f'<position name="{name}" joint="{name}" kp="{_KP[i]}" kv="{_KV[i]}" '
                     f'ctrlrange="{PIPER_LOWER[i]} {PIPER_UPPER[i]}"/>')
    for finger in FINGER_JOINTS:
        lines.append(f'<position name="{finger}" joint="{finger}" kp="400" kv="10" '
                     f'ctrlrange="0 {FINGER_STROKE}" forcerange="-20 20"/>')
    return "\n".join(lines)
