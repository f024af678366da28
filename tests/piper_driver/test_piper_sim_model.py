"""Simulated arm physics and controller rules, and its feedback schedule."""
from __future__ import annotations

import math

import pytest
from piper_sdk.kinematics.piper_fk import C_PiperForwardKinematics

from piper_driver.limits import PIPER_LOWER, PIPER_UPPER
from piper_driver.protocol import (
    ALL_MOTORS,
    ArmStatus,
    ArmStatusCode,
    CtrlMode,
    EmergencyStop,
    GripperCommand,
    JointCommand,
    MotionCtrl1,
    MotionCtrl2,
    MotorEnable,
    MoveMode,
)
from piper_driver.sim.device import MAX_CATCH_UP_S, SimConfig, SimulatedPiper
from piper_driver.sim.kinematics import end_pose
from piper_driver.sim.leader import _AMPLITUDE, _CENTER, ScriptedLeader
from piper_driver.sim.link import RawFrame
from piper_driver.sim.model import ArmModel, ModelConfig

DT = 0.005


def enabled_model(speed: int = 100) -> ArmModel:
    model = ArmModel(ModelConfig())
    model.apply(MotorEnable(ALL_MOTORS, True))
    model.apply(MotionCtrl2(CtrlMode.CAN, MoveMode.J, speed))
    return model


def simulate(model: ArmModel, seconds: float) -> list[tuple[float, float]]:
    trace = []
    for _ in range(round(seconds / DT)):
        model.advance(DT)
        trace.append((model.positions[0], model.velocities[0]))
    return trace


@pytest.mark.parametrize("speed", [100, 50])
def test_joint_tracks_its_target_under_velocity_and_acceleration_limits(speed: int) -> None:
    model = enabled_model(speed)
    model.apply(JointCommand(0, 1.0, 0.0))
    trace = simulate(model, 1.5)
    vmax, amax = 3.0 * speed / 100, 15.0
    speeds = [v for _, v in trace]
    assert max(speeds) == pytest.approx(vmax, rel=1e-6)
    changes = sorted(abs(b - a) for a, b in zip(speeds, speeds[1:], strict=False))
    assert changes[-2] <= amax * DT + 1e-9  # every tick but the landing one...
    assert changes[-1] <= 2 * amax * DT  # ...which absorbs the rounding of whole ticks
    positions = [q for q, _ in trace]
    assert all(b >= a for a, b in zip(positions, positions[1:], strict=False))  # no overshoot
    assert positions[-1] == 1.0
    # trapezoid: accelerate vmax/amax, cruise, brake; reached within 2 ticks of the ideal time
    ideal = 1.0 / vmax + vmax / amax
    reached = next(i for i, q in enumerate(positions) if q == 1.0) * DT
    assert reached == pytest.approx(ideal, abs=2 * DT + 0.01)


def test_targets_are_ignored_unless_enabled_in_can_joint_mode() -> None:
    model = ArmModel(ModelConfig())
    model.apply(MotionCtrl2(CtrlMode.CAN, MoveMode.J, 100))
    model.apply(JointCommand(0, 0.5, 0.0))
    assert model.targets[0] == 0.0 and model.counters["ignored_disabled"] == 2
    model.apply(MotorEnable(ALL_MOTORS, True))
    model.apply(MotionCtrl2(CtrlMode.CAN, MoveMode.P, 100))
    model.apply(JointCommand(0, 0.5, 0.0))
    assert model.targets[0] == 0.0 and model.counters["ignored_mode"] == 1


def test_out_of_limit_target_is_refused_and_flagged() -> None:
    model = enabled_model()
    model.apply(JointCommand(1, -3.0, 0.2))  # joint 3 below -2.967, joint 4 fine
    assert model.targets[2] == 0.0 and model.targets[3] == 0.2
    assert model.arm_state == ArmStatusCode.TARGET_EXCEEDS_LIMIT
    assert model.limit_errors == 0b100
    model.apply(JointCommand(1, -1.0, 0.2))
    assert model.arm_state == ArmStatusCode.NORMAL and model.targets[2] == -1.0


def test_emergency_stop_freezes_until_resumed() -> None:
    model = enabled_model()
    model.apply(JointCommand(0, 1.0, 0.0))
    simulate(model, 0.1)
    frozen = model.positions[0]
    model.apply(MotionCtrl1(emergency_stop=EmergencyStop.STOP))
    model.apply(JointCommand(0, -1.0, 0.0))
    simulate(model, 0.2)
    assert model.positions[0] == frozen and model.arm_state == ArmStatusCode.EMERGENCY_STOP
    model.apply(MotionCtrl1(emergency_stop=EmergencyStop.RESUME))
    model.apply(JointCommand(0, -1.0, 0.0))
    simulate(model, 0.2)
    assert model.positions[0] < frozen


def test_gripper_follows_its_own_frame() -> None:
    model = enabled_model()
    model.apply(GripperCommand(0.05, 1.0, 0x01))
    simulate(model, 1.0)
    assert model.positions[6] == 0.05
    model.apply(GripperCommand(0.0, 0.0, 0x00))
    assert not model.enabled[6]


def test_only_a_follower_obeys_leader_frames() -> None:
    follower = ArmModel(ModelConfig(enabled=True, follower=True))
    other = ArmModel(ModelConfig(enabled=True))
    for model in (follower, other):
        model.apply(JointCommand(0, 0.4, 0.4), from_leader=True)
    assert follower.targets[:2] == [0.4, 0.4] and other.targets[:2] == [0.0, 0.0]


@pytest.mark.parametrize("q", [[0.0] * 6, [0.3, 0.5, -0.7, 0.2, -0.4, 0.9],
                               [-1.2, 2.0, -2.5, 1.0, 1.1, -2.0]])
def test_forward_kinematics_agrees_with_the_vendor_sdk(q: list[float]) -> None:
    x, y, z, roll, pitch, yaw = end_pose(q)
    vendor = C_PiperForwardKinematics(0x01).CalFK(q)[-1]  # mm and degrees
    assert [x * 1000, y * 1000, z * 1000] == pytest.approx(vendor[:3], abs=1e-6)
    assert [math.degrees(a) for a in (roll, pitch, yaw)] == pytest.approx(vendor[3:], abs=1e-6)


def test_feedback_schedule_and_pause() -> None:
    sim = SimulatedPiper(SimConfig(feedback_hz=200.0, driver_info_hz=100.0, low_speed_hz=10.0))
    ids = [[f.can_id for f in sim.tick(t * DT)] for t in range(40)]
    assert ids[0][:8] == [0x2A1, 0x2A2, 0x2A3, 0x2A4, 0x2A5, 0x2A6, 0x2A7, 0x2A8]
    assert sum(0x251 in tick for tick in ids) == 20  # every other tick
    assert sum(0x261 in tick for tick in ids) == 2  # every 20th tick
    sim.paused = True
    assert sim.tick(1.0) == []


class _Clock(ArmModel):
    """Records each advance, to see how a stalled tick is caught up."""

    def __init__(self) -> None:
        super().__init__(ModelConfig())
        self.steps: list[float] = []

    def advance(self, dt: float) -> None:
        self.steps.append(dt)


def test_a_stalled_tick_is_caught_up_in_bounded_steps() -> None:
    sim = SimulatedPiper()
    sim.model = clock = _Clock()
    sim.tick(10.0)
    sim.tick(10.005)
    sim.tick(10.355)  # the machine stalled for 350 ms
    assert clock.steps == pytest.approx([0.005, 0.1, 0.1, 0.1, 0.05])
    assert sim.lost_s == 0.0
    sim.tick(10.355 + MAX_CATCH_UP_S + 0.5)  # beyond the catch-up limit: that time is lost
    assert sum(clock.steps[5:]) == pytest.approx(MAX_CATCH_UP_S)
    assert sim.lost_s == pytest.approx(0.5)


def test_status_feedback_reports_motion() -> None:
    sim = SimulatedPiper(SimConfig(model=ModelConfig(enabled=True)))
    sim.receive(RawFrame(0x155, JointCommand(0, 0.3, 0.0).encode()))
    status = [f for f in sim.tick(0.0) + sim.tick(DT) if isinstance(f, ArmStatus)][-1]
    assert (status.ctrl_mode, status.move_mode, status.motion_status) == (0x01, 0x01, 1)


def test_bad_frames_from_the_bus_are_counted_not_raised() -> None:
    sim = SimulatedPiper()
    sim.receive(RawFrame(0x7F0, bytes(8)))
    sim.receive(RawFrame(0x471, bytes.fromhex("0709")))
    sim.receive(RawFrame(0x155, bytes(8), extended=True))
    assert dict(sim.counters.unknown) == {0x7F0: 1, 0x155: 1}
    assert dict(sim.counters.malformed) == {0x471: 1}


def test_scripted_leader_stays_inside_the_limits() -> None:
    for c, a, lo, hi in zip(_CENTER, _AMPLITUDE, PIPER_LOWER, PIPER_UPPER, strict=True):
        assert lo <= c - a and c + a <= hi
    leader = ScriptedLeader()
    frames = leader.frames(1.0)
    assert [f.can_id for f in frames] == [0x155, 0x156, 0x157, 0x159]
