"""The workcell in MuJoCo: physics stepped in fixed substeps, the arm following a reference,
sounding contacts reported per step, the board erased under the eraser, the scale's load.

Thread-safe through ``lock``: the physics thread holds it while stepping; renderers hold it only
to copy the state into their scene.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from audio_vla_sim.contacts import ContactSample
from audio_vla_sim.erasing import EraseConfig, MarkBoard
from audio_vla_sim.layout import DEFAULT_LAYOUT, TASKS, Layout
from audio_vla_sim.piper_mjcf import FINGER_JOINTS
from audio_vla_sim.workcell_mjcf import BOARD_TEXTURE, mark_texture_shape, material_of, workcell_xml
from piper_driver.limits import ARM_JOINTS, DOF, JOINT_NAMES, PIPER_LOWER, PIPER_UPPER

# Where the arm starts: above the table, clear of the board and the bowl, gripper closed on the
# tool.
HOME: tuple[float, ...] = (0.0, 0.9, -0.9, 0.0, 0.95, 0.0, 0.0)
_SETTLE_S = 0.6  # particles settle in the bowl before simulated time starts


@dataclass(frozen=True)
class WorldConfig:
    task: str = "EAWM"
    layout: Layout = DEFAULT_LAYOUT
    initial: tuple[float, ...] = HOME
    camera_size: tuple[int, int] = (240, 320)  # height, width
    erase: EraseConfig = field(default_factory=EraseConfig)
    mark_seed: int = 0

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; known: {', '.join(TASKS)}")
        if len(self.initial) != DOF:
            raise ValueError(f"initial pose needs {DOF} values ({', '.join(JOINT_NAMES)})")
        for name, q, lo, hi in zip(JOINT_NAMES, self.initial, PIPER_LOWER, PIPER_UPPER,
                                   strict=True):
            if not lo <= q <= hi:
                raise ValueError(f"initial {name} = {q} is outside [{lo}, {hi}]")


ContactSink = Callable[[float, list[ContactSample], np.ndarray], None]


class Workcell:
    def __init__(self, config: WorldConfig | None = None) -> None:
        self.config = c = config or WorldConfig()
        self.model = mujoco.MjModel.from_xml_string(workcell_xml(c.task, c.layout, c.camera_size))
        self.data = mujoco.MjData(self.model)
        self.lock = threading.RLock()
        self.contact_sink: ContactSink | None = None
        m = self.model
        self._qadr = [m.joint(n).qposadr[0] for n in JOINT_NAMES[:ARM_JOINTS]]
        self._vadr = [m.joint(n).dofadr[0] for n in JOINT_NAMES[:ARM_JOINTS]]
        self._finger_qadr = [m.joint(n).qposadr[0] for n in FINGER_JOINTS]
        self._finger_vadr = [m.joint(n).dofadr[0] for n in FINGER_JOINTS]
        self._hand = m.body("hand").id
        self._geom_names = [m.geom(i).name for i in range(m.ngeom)]
        self._materials = [material_of(n) for n in self._geom_names]
        self._body_names = [m.body(i).name for i in range(m.nbody)]
        # Sound participants: bodies, except that all particles are one (the oats).
        self._participant = ["oats" if n.startswith("oat") else n for n in self._body_names]
        arm_bodies = self._subtree(m.body("base").id)
        # A contact sounds when the gripper, the held tool or the arm takes part.
        self._sounding = np.array([m.geom_bodyid[g] in arm_bodies for g in range(m.ngeom)])
        self._size = [float(np.max(m.geom_size[g]) if m.geom_type[g] != 0 else 1.0)
                      for g in range(m.ngeom)]
        self._felt = m.geom("eraser_felt").id if c.task == "EAWM" else -1
        self._board = m.geom("board").id
        self._scale_geoms = {g for g in range(m.ngeom)
                             if m.geom_bodyid[g] == self._body_id("scale")}
        shape = mark_texture_shape(c.layout)
        self.board = MarkBoard(shape, c.layout.board_center, c.layout.board_size, c.erase)
        if c.task == "EAWM":
            self.board.draw_default_marks(c.mark_seed)
        self._texture = m.texture(BOARD_TEXTURE).id
        self._write_texture()
        self._pending = 0.0
        self._f6 = np.zeros(6)
        self._v1 = np.zeros(6)
        self._v2 = np.zeros(6)
        self.steps = 0
        self._set_joints(c.initial)
        self.follow(c.initial, 0.0)
        mujoco.mj_forward(m, self.data)
        if self._scale_geoms:
            for _ in range(round(_SETTLE_S / m.opt.timestep)):
                mujoco.mj_step(m, self.data)
        self.data.time = 0.0

    # --- structure -------------------------------------------------------------------------------

    def _body_id(self, name: str) -> int:
        return self._body_names.index(name) if name in self._body_names else -1

    def _subtree(self, root: int) -> set[int]:
        out, parents = {root}, self.model.body_parentid
        for b in range(self.model.nbody):
            p = b
            while p > 0:
                if p == root:
                    out.add(b)
                    break
                p = parents[p]
        return out

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    # --- arm -------------------------------------------------------------------------------------

    def _set_joints(self, q: Sequence[float]) -> None:
        for adr, v in zip(self._qadr, q[:ARM_JOINTS], strict=True):
            self.data.qpos[adr] = v
        for adr in self._finger_qadr:
            self.data.qpos[adr] = q[ARM_JOINTS] / 2.0

    def follow(self, reference: Sequence[float], dt: float) -> None:
        """Servo the arm toward ``reference`` (6 joints rad + gripper m) for ``dt`` s of physics,
        in whole substeps (the remainder carries over to the next call)."""
        with self.lock:
            ctrl = self.data.ctrl
            ctrl[:ARM_JOINTS] = reference[:ARM_JOINTS]
            ctrl[ARM_JOINTS:ARM_JOINTS + 2] = reference[ARM_JOINTS] / 2.0
            self._pending += dt
            h = self.timestep
            while self._pending >= h * 0.5:
                self._pending -= h
                mujoco.mj_step(self.model, self.data)
                self.steps += 1
                self._after_step()

    def measured(self) -> tuple[list[float], list[float]]:
        d = self.data
        q = [float(d.qpos[a]) for a in self._qadr]
        v = [float(d.qvel[a]) for a in self._vadr]
        q.append(float(sum(d.qpos[a] for a in self._finger_qadr)))
        v.append(float(sum(d.qvel[a] for a in self._finger_vadr)))
        return q, v

    def set_time(self, t: float) -> None:
        self.data.time = t

    # --- per step --------------------------------------------------------------------------------

    def _after_step(self) -> None:
        d, m = self.data, self.model
        n = d.ncon
        if n == 0:
            if self.contact_sink is not None:
                self.contact_sink(self.time - self.timestep, [], d.xpos[self._hand].copy())
            return
        geoms = d.contact.geom[:n]
        sounding = np.flatnonzero(self._sounding[geoms[:, 0]] | self._sounding[geoms[:, 1]])
        pairs: dict[tuple[str, str], list] = {}
        felt_force = 0.0
        for i in sounding:
            g1, g2 = int(geoms[i, 0]), int(geoms[i, 1])
            mujoco.mj_contactForce(m, d, int(i), self._f6)
            force = float(self._f6[0])
            if self._felt in (g1, g2) and self._board in (g1, g2):
                felt_force += force
            b1 = self._participant[m.geom_bodyid[g1]]
            b2 = self._participant[m.geom_bodyid[g2]]
            key = (b1, b2) if b1 <= b2 else (b2, b1)
            entry = pairs.get(key)
            if entry is None or force > entry[1]:
                total = force + (entry[0] if entry else 0.0)
                pairs[key] = [total, force, int(i), g1, g2]
            else:
                entry[0] += force
        samples = [self._sample(key, *entry) for key, entry in pairs.items()]
        if felt_force > 0.0:
            self._erase(felt_force)
        if self.contact_sink is not None:
            self.contact_sink(self.time - self.timestep, samples, d.xpos[self._hand].copy())

    def _sample(self, key: tuple[str, str], total: float, _strongest: float, i: int, g1: int,
                g2: int) -> ContactSample:
        m, d = self.model, self.data
        frame = d.contact.frame[i]
        px, py, pz = (float(v) for v in d.contact.pos[i])
        rel = [0.0, 0.0, 0.0]
        for g, out, sign in ((g1, self._v1, -1.0), (g2, self._v2, 1.0)):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, g, out, 0)
            wx, wy, wz, vx, vy, vz = (float(v) for v in out)
            gx, gy, gz = (float(v) for v in d.geom_xpos[g])
            rx, ry, rz = px - gx, py - gy, pz - gz  # velocity at the contact point: v + w x r
            rel[0] += sign * (vx + wy * rz - wz * ry)
            rel[1] += sign * (vy + wz * rx - wx * rz)
            rel[2] += sign * (vz + wx * ry - wy * rx)
        nx, ny, nz = float(frame[0]), float(frame[1]), float(frame[2])
        normal = rel[0] * nx + rel[1] * ny + rel[2] * nz
        slip = math.sqrt(max((rel[0] - normal * nx) ** 2 + (rel[1] - normal * ny) ** 2
                             + (rel[2] - normal * nz) ** 2, 0.0))
        a, b = self._materials[g1], self._materials[g2]
        return ContactSample(key, (a, b) if a <= b else (b, a), total, slip, max(-normal, 0.0),
                             min(self._size[g1], self._size[g2]), (px, py, pz))

    def _erase(self, force: float) -> None:
        d = self.data
        felt = self._felt
        half = self.model.geom_size[felt]
        rot = d.geom_xmat[felt].reshape(3, 3)
        centre = d.geom_xpos[felt]
        corners = [centre + rot @ np.array([sx * half[0], sy * half[1], 0.0])
                   for sx, sy in ((-1, -1), (-1, 1), (1, 1), (1, -1))]
        self.board.erase(np.array(corners)[:, :2], force, self.timestep)

    # --- the scale and the board -----------------------------------------------------------------

    def scale_load(self) -> float:
        """Vertical load (N, downward positive) on the scale pan and the bowl on it."""
        if not self._scale_geoms:
            return 0.0
        d, m = self.data, self.model
        load = 0.0
        with self.lock:
            n = d.ncon
            geoms = d.contact.geom[:n]
            for i in range(n):
                g1, g2 = int(geoms[i, 0]), int(geoms[i, 1])
                on1, on2 = g1 in self._scale_geoms, g2 in self._scale_geoms
                if on1 == on2:
                    continue
                mujoco.mj_contactForce(m, d, i, self._f6)
                fz = float((np.asarray(d.contact.frame[i]).reshape(3, 3).T @ self._f6[:3])[2])
                load += fz if on1 else -fz
        return load

    def particles_in(self, center: Sequence[float], radius: float) -> int:
        """How many particles lie within ``radius`` (horizontal) of ``center`` (x, y)."""
        n = 0
        for name in self._body_names:
            if name.startswith("oat"):
                p = self.data.xpos[self._body_id(name)]
                n += math.hypot(p[0] - center[0], p[1] - center[1]) < radius
        return n

    def _write_texture(self) -> None:
        m = self.model
        t = self._texture
        size = m.tex_height[t] * m.tex_width[t] * m.tex_nchannel[t]
        view = m.tex_data[m.tex_adr[t]:m.tex_adr[t] + size]
        view.reshape(m.tex_height[t], m.tex_width[t], m.tex_nchannel[t])[..., :3] = \
            self.board.texture_rgb()
        self.texture_version = self.board.version

    def refresh_texture(self) -> bool:
        """Copy the board's ink into the model's texture; True when it changed (re-upload)."""
        if self.board.version == self.texture_version:
            return False
        self._write_texture()
        return True

    @property
    def has_scale(self) -> bool:
        return bool(self._scale_geoms)

    @property
    def texture_id(self) -> int:
        return self._texture
