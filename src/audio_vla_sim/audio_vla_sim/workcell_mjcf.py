"""MJCF of the whole workcell: the Piper on a table, a whiteboard with an eraser in the hand
(EAWM) or a bowl of particles on a scale with a measuring spoon in the hand (S5GO), and the
third-person and wrist cameras.

Materials are named by geom name prefix in ``MATERIALS`` (what the sound library is keyed by);
the board's marks are a texture (``board_marks``) that the world rewrites as they are erased.
"""

from __future__ import annotations

import math

import numpy as np

from audio_vla_sim.layout import DEFAULT_LAYOUT, TASKS, Layout
from audio_vla_sim.piper_mjcf import actuators, arm_body, defaults

TIMESTEP = 0.002  # s
BOARD_TEXTURE = "board_marks"
MARK_TEXELS_PER_M = 800  # board texture resolution: 1.25 mm per texel

# Geom name prefix -> acoustic material (the sound library's keys).
MATERIALS: dict[str, str] = {
    "table": "wood",
    "board": "melamine",
    "eraser": "felt",
    "spoon": "steel",
    "bowl": "ceramic",
    "scale": "plastic",
    "cup": "plastic",
    "oat": "oat",
    "finger": "rubber",
    "hand": "aluminium",
    "link": "aluminium",
    "joint": "aluminium",
    "base": "aluminium",
}


THIRD_PERSON_POS = (0.86, 0.0, 0.74)
THIRD_PERSON_TARGET = (0.28, 0.0, 0.0)


def look_at(pos: tuple[float, float, float], target: tuple[float, float, float],
            ) -> tuple[str, str]:
    """``pos`` and ``xyaxes`` of a camera at ``pos`` looking at ``target``, horizon level."""
    forward = np.subtract(target, pos, dtype=float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return (" ".join(f"{v:.4f}" for v in pos),
            " ".join(f"{v:.4f}" for v in (*right, *up)))


def mark_texture_shape(layout: Layout) -> tuple[int, int]:
    """(rows, columns) of the board texture: columns run along world x (far edge first), rows
    along world y (the +y edge first), as MuJoCo maps a 2-D texture onto a plane."""
    sx, sy = layout.board_size
    return round(sy * MARK_TEXELS_PER_M), round(sx * MARK_TEXELS_PER_M)


def material_of(geom_name: str) -> str:
    for prefix, material in MATERIALS.items():
        if geom_name.startswith(prefix):
            return material
    return "default"


def _tool(task: str, layout: Layout) -> str:
    from audio_vla_sim.piper_mjcf import TCP_OFFSET

    if task == "EAWM":
        hx, hy, hz = layout.eraser_half
        # The pad's felt face is the tool centre: TCP_OFFSET from the flange.
        return f"""
  <body name="eraser" pos="0 0 {TCP_OFFSET - hz:.4f}">
    <geom name="eraser_body" type="box" size="{hx} {hy} {hz * 0.7:.4f}" pos="0 0 {-hz * 0.3:.4f}"
          rgba="0.15 0.25 0.6 1" mass="0.04"/>
    <geom name="eraser_felt" type="box" size="{hx} {hy} {hz * 0.3:.4f}" pos="0 0 {hz * 0.7:.4f}"
          rgba="0.45 0.45 0.47 1" mass="0.01" friction="0.6 0.01 0.001"/>
  </body>"""
    # A measuring spoon: a handle along the hand's axis and a small cup at its end whose
    # opening faces the hand, so it fills when pushed into the oats and holds them when lifted.
    r, depth, wall = layout.spoon_radius, layout.spoon_depth, 0.0015
    walls = []
    n = 8
    for k in range(n):
        a = 2 * math.pi * k / n
        walls.append(
            f'<geom name="spoon_wall{k}" type="box" size="{wall} {r * math.tan(math.pi / n):.4f} '
            f'{depth / 2:.4f}" pos="{(r + wall) * math.cos(a):.4f} {(r + wall) * math.sin(a):.4f} '
            f'{-depth / 2:.4f}" euler="0 0 {a:.4f}" rgba="0.75 0.76 0.78 1" mass="0.002"/>')
    cup_bottom = TCP_OFFSET + 0.02
    return f"""
  <body name="spoon" pos="0 0 {cup_bottom:.4f}">
    <geom name="spoon_handle" type="capsule" fromto="0 0 {-(cup_bottom - 0.045):.4f} {r:.4f} 0
          {-depth:.4f}" size="0.004" rgba="0.75 0.76 0.78 1" mass="0.01"/>
    <geom name="spoon_bottom" type="cylinder" size="{r + wall:.4f} {wall}" pos="0 0 {wall}"
          rgba="0.75 0.76 0.78 1" mass="0.004"/>
    <body name="spoon_cup" pos="0 0 0" euler="3.14159 0 0">{"".join(walls)}</body>
  </body>"""


def _bowl(layout: Layout) -> str:
    """Scale pan and bowl as one static body: what rests on them is what the scale weighs."""
    (bx, by), r, h, s = layout.bowl_center, layout.bowl_radius, layout.bowl_height, \
        layout.scale_height
    n, wall = 10, 0.004
    walls = []
    for k in range(n):
        a = 2 * math.pi * k / n
        side = (r + wall) * math.tan(math.pi / n)
        walls.append(
            f'<geom name="bowl_wall{k}" type="box" size="{wall} {side:.4f} {h / 2:.4f}" '
            f'pos="{(r + wall) * math.cos(a):.4f} {(r + wall) * math.sin(a):.4f} '
            f'{s + h / 2:.4f}" euler="0 0 {a:.4f}" rgba="0.93 0.9 0.82 1"/>')
    return f"""
<body name="scale" pos="{bx} {by} 0">
  <geom name="scale_pan" type="box" size="0.09 0.09 {s / 2}" pos="0 0 {s / 2}"
        rgba="0.2 0.2 0.22 1"/>
  <geom name="bowl_bottom" type="cylinder" size="{r + wall} 0.002" pos="0 0 {s + 0.002}"
        rgba="0.93 0.9 0.82 1"/>
  {"".join(walls)}
</body>"""


def _particles(layout: Layout) -> str:
    """Oat-like particles stacked in a grid inside the bowl; they settle before time starts."""
    (bx, by), r = layout.bowl_center, layout.particle_radius
    pitch = 2.3 * r
    per_row = int((layout.bowl_radius * 1.3) / pitch)
    cells = [(i, j) for i in range(-per_row, per_row + 1) for j in range(-per_row, per_row + 1)
             if math.hypot(i * pitch, j * pitch) < layout.bowl_radius - 1.5 * r]
    out = []
    for k in range(layout.particles):
        layer, (i, j) = divmod(k, len(cells))[0], cells[k % len(cells)]
        x, y = bx + i * pitch + 0.3 * r * (layer % 2), by + j * pitch
        z = layout.scale_top + 0.004 + r + layer * pitch
        out.append(f'<body name="oat{k}" pos="{x:.4f} {y:.4f} {z:.4f}"><freejoint/>'
                   f'<geom name="oat{k}" class="oat"/></body>')
    return "\n".join(out)


def _cup(layout: Layout) -> str:
    (cx, cy), h = layout.cup_center, layout.cup_half
    sides = []
    for k, (dx, dy, sx, sy) in enumerate(((h, 0, 0.003, h), (-h, 0, 0.003, h),
                                          (0, h, h, 0.003), (0, -h, h, 0.003))):
        sides.append(f'<geom name="cup_side{k}" type="box" size="{sx} {sy} 0.03" '
                     f'pos="{dx} {dy} 0.03" rgba="0.3 0.55 0.35 1"/>')
    return f"""
<body name="cup" pos="{cx} {cy} 0">
  <geom name="cup_bottom" type="box" size="{h} {h} 0.002" pos="0 0 0.002" rgba="0.3 0.55 0.35 1"/>
  {"".join(sides)}
</body>"""


def workcell_xml(task: str = "EAWM", layout: Layout = DEFAULT_LAYOUT,
                 camera_size: tuple[int, int] = (240, 320)) -> str:
    """The complete MJCF for ``task`` (which tool the hand holds)."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; known: {', '.join(TASKS)}")
    (bx, by), (sx, sy), t = layout.board_center, layout.board_size, layout.board_thickness
    tex_h, tex_w = mark_texture_shape(layout)
    cam_pos, cam_axes = look_at(THIRD_PERSON_POS, THIRD_PERSON_TARGET)
    height, width = camera_size
    return f"""<mujoco model="audio_vla_workcell_{task.lower()}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="pyramidal"
          iterations="30" ls_iterations="8" tolerance="1e-6"/>
  <visual>
    <global offwidth="{max(width, 320)}" offheight="{max(height, 240)}"/>
    <quality shadowsize="0" offsamples="0" numslices="12" numstacks="6"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>
  </visual>
  <asset>
    <texture name="{BOARD_TEXTURE}" type="2d" builtin="flat" rgb1="1 1 1" rgb2="1 1 1"
             width="{tex_w}" height="{tex_h}"/>
    <material name="board_surface" texture="{BOARD_TEXTURE}" specular="0.1"/>
    <texture name="wood" type="2d" builtin="flat" rgb1="0.42 0.33 0.25" width="8" height="8"/>
    <material name="table" texture="wood" specular="0.05"/>
  </asset>
  <default>
    {defaults()}
    <default class="oat">
      <geom type="sphere" size="{layout.particle_radius}" mass="{layout.particle_mass}"
            rgba="0.86 0.76 0.55 1" contype="1" conaffinity="3" friction="0.8 0.005 0.0005"
            solref="0.004 1" condim="3"/>
    </default>
    <geom contype="1" conaffinity="3"/>
  </default>
  <worldbody>
    <light name="lamp" pos="0.4 0.2 1.6" dir="0 0 -1" diffuse="0.5 0.5 0.5" castshadow="false"/>
    <camera name="third_person" pos="{cam_pos}" xyaxes="{cam_axes}" fovy="60"/>
    <geom name="wall" type="box" size="0.02 1.2 0.8" pos="-0.5 0 0.4" rgba="0.55 0.56 0.6 1"
          contype="0" conaffinity="0"/>
    <geom name="floor" type="box" size="1.5 1.5 0.01" pos="0.3 0 -0.76" rgba="0.35 0.35 0.37 1"
          contype="0" conaffinity="0"/>
    <geom name="table" type="box" size="0.45 0.6 0.02" pos="0.25 0 -0.02" material="table"/>
    <body name="board" pos="{bx} {by} {t / 2}">
      <geom name="board" type="box" size="{sx / 2} {sy / 2} {t / 2}" rgba="0.9 0.9 0.9 1"
            friction="0.3 0.005 0.0001"/>
      <geom name="board_surface" type="plane" size="{sx / 2} {sy / 2} 0.01"
            pos="0 0 {t / 2 + 0.0002}" material="board_surface" contype="0" conaffinity="0"/>
    </body>
    {_bowl(layout) if task == "S5GO" else ""}
    {_cup(layout) if task == "S5GO" else ""}
    {_particles(layout) if task == "S5GO" else ""}
    {arm_body(_tool(task, layout))}
  </worldbody>
  <contact>
    <exclude body1="hand" body2="{'eraser' if task == 'EAWM' else 'spoon'}"/>
  </contact>
  <actuator>
    {actuators()}
  </actuator>
</mujoco>"""
