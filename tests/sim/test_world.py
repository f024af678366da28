"""The MuJoCo workcell without ROS: kinematics, contact audio timing, erasing seen by the
whiteboard scorer, the scale."""

from __future__ import annotations

import numpy as np
import pytest

from audio_vla_core.tcr.whiteboard import WhiteboardConfig, WhiteboardTracker
from audio_vla_sim import ik
from audio_vla_sim.pipeline import SimOutputs
from audio_vla_sim.rendering import CameraRenderer, project
from audio_vla_sim.world import HOME, Workcell, WorldConfig
from piper_driver.limits import PIPER_LOWER, PIPER_UPPER
from piper_driver.sim.kinematics import end_pose

TICK = 0.005


def drive(world: Workcell, outputs: SimOutputs | None, goal, seconds: float, start=None):
    """Move the reference linearly from ``start`` to ``goal`` (7 values) over ``seconds``."""
    start = list(start or goal)
    n = max(1, round(seconds / TICK))
    blocks = []
    for k in range(1, n + 1):
        ref = [a + (b - a) * k / n for a, b in zip(start, goal, strict=True)]
        world.follow(ref, TICK)
        if outputs is not None:
            blocks += outputs.tick()
    return blocks


def test_mujoco_flange_is_the_drivers_forward_kinematics():
    world = Workcell(WorldConfig("EAWM"))
    m, d = world.model, world.data
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(PIPER_LOWER[:6], PIPER_UPPER[:6])
        for i, v in enumerate(q):
            d.qpos[m.joint(f"joint{i + 1}").qposadr[0]] = v
        import mujoco

        mujoco.mj_kinematics(m, d)
        assert np.allclose(d.xpos[m.body("link6").id], end_pose(q)[:3], atol=1e-9)


def test_no_contact_no_sound(library):
    world = Workcell(WorldConfig("EAWM"))
    outputs = SimOutputs(world, library)
    blocks = drive(world, outputs, HOME, 1.0)
    assert len(blocks) == 25 and [b.first_frame for b in blocks] == [1764 * k for k in range(25)]
    assert not np.any(np.concatenate([b.data for b in blocks]))


def test_contact_onset_to_audio_onset_within_1_ms(library):
    world = Workcell(WorldConfig("EAWM"))
    outputs = SimOutputs(world, library)
    top = world.config.layout.board_top
    above = (*ik.solve(world.model, (0.3, 0.12, top + 0.03), (0, 0, -1), HOME), 0.0)
    into = (*ik.solve(world.model, (0.3, 0.12, top - 0.003), (0, 0, -1), above), 0.0)
    felt, board = world.model.geom("eraser_felt").id, world.model.geom("board").id
    first_contact: list[float] = []
    sink = world.contact_sink

    def watch(t, samples, hand):  # the raw contact list of every physics step
        geoms = world.data.contact.geom[: world.data.ncon]
        if not first_contact and any({int(a), int(b)} == {felt, board} for a, b in geoms):
            first_contact.append(t)
        sink(t, samples, hand)

    world.contact_sink = watch
    blocks = drive(world, outputs, above, 1.5, HOME)
    assert not first_contact and not np.any(np.concatenate([b.data for b in blocks]))
    blocks += drive(world, outputs, into, 1.0, above)  # ~3 cm/s onto the board
    blocks += drive(world, outputs, into, 0.2)
    assert first_contact, "the eraser never reached the board"
    audio = np.concatenate([b.data for b in blocks])
    onset = np.flatnonzero(np.abs(audio[:, 0]) > 0)[0] / 44100
    assert abs(onset - first_contact[0]) <= 0.001, (onset, first_contact[0])
    assert 1.5 < first_contact[0] < 2.5


def test_erasing_shows_as_fewer_marks_in_the_third_person_camera(library):
    world = Workcell(WorldConfig("EAWM"))
    with CameraRenderer(world, ["third_person"], 240, 320) as renderer:
        _, before = renderer.render()
        layout = world.config.layout
        corners = project(world, "third_person", np.array(layout.board_corners()), 240, 320)
        config = WhiteboardConfig(board_corners=tuple(corners.reshape(-1)),
                                  board_width_mm=layout.board_size[1] * 1000,
                                  board_height_mm=layout.board_size[0] * 1000,
                                  baseline_frames=1, occlusion_margin_mm=5.0)
        tracker = WhiteboardTracker(config)
        start = tracker.observe(before["third_person"])
        assert start is not None and start.marks_mm2 > 2000
        area0 = world.board.mark_area_m2()
        top = layout.board_top
        (cx, cy), sy = layout.board_center, layout.board_size[1]
        q = list(HOME)
        path = [(cx - 0.04, cy - sy * 0.33, top + 0.03), (cx - 0.04, cy - sy * 0.33, top - 0.002),
                (cx - 0.04, cy + sy * 0.33, top - 0.002), (cx - 0.04, cy + sy * 0.33, top + 0.03)]
        for p in path:
            goal = (*ik.solve(world.model, p, (0, 0, -1), q), 0.0)
            drive(world, None, goal, 1.2, q)
            q = list(goal)
        drive(world, None, HOME, 1.5, q)
        assert world.board.mark_area_m2() < 0.85 * area0
        _, after = renderer.render()
    progress = tracker.observe(after["third_person"])
    assert progress is not None and progress.erased_mm2 > 0.1 * start.marks_mm2


def test_scale_weighs_the_oats(library):
    world = Workcell(WorldConfig("S5GO"))
    outputs = SimOutputs(world, library)
    drive(world, outputs, HOME, 0.5)
    reading = outputs.scale_reading()
    layout = world.config.layout
    expected = outputs.scale.config.tare_mass_g + layout.particles * layout.particle_mass * 1000
    assert reading is not None and reading.stable
    assert reading.grams == pytest.approx(expected, abs=0.5)
