"""The driver's bus layer and control loop against the simulated arm, in one process.

python-can's ``virtual`` interface connects them like a real bus; the reconnect test uses the
SLCAN pty, whose device can really disappear and come back.
"""
from __future__ import annotations

import itertools
import statistics
import threading
import time

import can
import pytest

from piper_driver.arm import BusConfig, PiperArm
from piper_driver.chunk_executor import ChunkExecutor, ExecutorConfig
from piper_driver.control_loop import ControlLoop
from piper_driver.limits import JOINT_NAMES
from piper_driver.protocol import MotionCtrl1
from piper_driver.sim.device import SimConfig, SimulatedPiper
from piper_driver.sim.leader import ScriptedLeader
from piper_driver.sim.link import CanBusLink, RawFrame
from piper_driver.sim.model import ModelConfig
from piper_driver.sim.runner import SimRunner
from piper_driver.sim.slcan import SlcanServer
from support.processes import wait_for

_channels = itertools.count()
SIM_PRIORITY = 40  # as in conftest: the emulated hardware keeps time under load
START = (0.1, 0.4, -0.3, 0.0, 0.2, 0.0, 0.01)


class Trace:
    """Frames the simulated arm received, with their arrival times."""

    def __init__(self) -> None:
        self.frames: list[tuple[float, RawFrame]] = []
        self._lock = threading.Lock()

    def __call__(self, t: float, raw: RawFrame) -> None:
        with self._lock:
            self.frames.append((t, raw))

    def times(self, can_id: int) -> list[float]:
        with self._lock:
            return [t for t, raw in self.frames if raw.can_id == can_id]


@pytest.fixture
def channel() -> str:
    return f"piper-test-{next(_channels)}"


def start_sim(channel: str, **kw) -> tuple[SimRunner, Trace]:
    trace = Trace()
    model = ModelConfig(initial=START, enabled=kw.pop("enabled", False),
                        follower=kw.get("leader") is not None)
    runner = SimRunner(SimulatedPiper(SimConfig(model=model)),
                       CanBusLink(can.Bus(interface="virtual", channel=channel)), trace=trace,
                       realtime_priority=SIM_PRIORITY, **kw)
    runner.start()
    return runner, trace


def collect(channel: str, **kw) -> tuple[PiperArm, list]:
    samples: list = []
    config = BusConfig(interface="virtual", channel=channel, **{"realtime_priority": 49, **kw})
    arm = PiperArm(config, on_state=samples.append)
    arm.start()
    return arm, samples


def test_feedback_becomes_200_hz_joint_samples(channel: str) -> None:
    sim, _ = start_sim(channel)
    arm, samples = collect(channel)
    try:
        wait_for(lambda: len(samples) > 10, 5.0, "first joint samples")
        n0, t0 = len(samples), time.monotonic()
        time.sleep(1.0)
        rate = (len(samples) - n0) / (time.monotonic() - t0)
        assert 170 <= rate <= 215, f"{rate:.1f} samples/s"
        last = samples[-1]
        assert last.positions == pytest.approx(START, abs=1e-5)
        assert last.velocities[:6] == (0.0,) * 6 and last.generation == 1
        stamps = [s.stamp for s in samples]
        assert stamps == sorted(stamps) and abs(stamps[-1] - time.time()) < 0.5
        rates = arm.counters.rates()
        assert 150 < rates[0x2A5] < 230 and 150 < rates[0x251] < 230 and rates[0x261] < 15
    finally:
        arm.close()
        sim.close()


def test_garbage_is_counted_per_id_and_feedback_goes_on(channel: str) -> None:
    sim, _ = start_sim(channel, garbage_hz=50.0)
    arm, samples = collect(channel)
    try:
        wait_for(lambda: arm.counters.malformed[0x2A5] >= 20, 5.0, "malformed 0x2A5 counted")
        assert arm.counters.unknown[0x7F0] >= 20  # unknown id
        assert arm.counters.unknown[0x2A5] >= 20  # the extended-id frame with a known number
        assert arm.counters.last_error[0x2A5] == "expected 8 data bytes, got 3"
        n = len(samples)
        time.sleep(0.3)
        assert len(samples) - n >= 40  # still ~200 Hz
        assert arm.feedback.restarted_cycles == 0  # the short frames never entered a cycle
    finally:
        arm.close()
        sim.close()


def test_garbled_slcan_lines_are_counted_and_the_next_frames_decode(tmp_path) -> None:
    sim = SimRunner(SimulatedPiper(SimConfig(driver_info_hz=0, low_speed_hz=0)),
                    SlcanServer(tmp_path / "piper"), garbage_hz=50.0)
    sim.start()
    samples: list = []
    arm = PiperArm(BusConfig(interface="slcan", channel=str(tmp_path / "piper")),
                   on_state=samples.append)
    arm.start()
    try:  # each garbage burst ends with a line that is not even a frame ("tXYZ8GG")
        wait_for(lambda: arm.link_errors >= 10, 5.0, "undecodable lines counted")
        assert arm.counters.unknown[0x7F0] >= 10 and arm.counters.malformed[0x2A5] >= 10
        assert arm.connected and arm.faults == 0 and arm.generation == 1
        n, errors = len(samples), arm.link_errors
        wait_for(lambda: len(samples) >= n + 20 and arm.link_errors > errors, 3.0,
                 "complete cycles between further garbage")
    finally:
        arm.close()
        sim.close()


def test_bus_off_closes_and_reopens_with_a_new_generation(channel: str) -> None:
    sim, _ = start_sim(channel)
    arm, samples = collect(channel, reconnect_min_s=0.05)
    injector = can.Bus(interface="virtual", channel=channel)
    try:
        wait_for(lambda: arm.latest is not None, 5.0, "feedback")
        assert arm.send([MotionCtrl1()], generation=1)
        injector.send(can.Message(arbitration_id=0x40, is_error_frame=True, dlc=8))
        wait_for(lambda: arm.faults == 1, 2.0, "bus-off fault")
        wait_for(lambda: arm.generation == 2 and arm.latest is not None, 3.0, "reopened bus")
        assert arm.latest.generation == 2 and arm.error_frames == 1
        assert "bus-off" in arm.last_error
        assert not arm.send([MotionCtrl1()], generation=1)  # decided before the fault
        assert arm.tx_refused == 1 and arm.send([MotionCtrl1()], generation=2)
    finally:
        injector.shutdown()
        arm.close()
        sim.close()


def test_unplugged_adapter_is_reopened_with_back_off(tmp_path) -> None:
    path = tmp_path / "piper"

    def device() -> SimRunner:
        runner = SimRunner(SimulatedPiper(SimConfig(driver_info_hz=0, low_speed_hz=0)),
                           SlcanServer(path))
        runner.start()
        return runner

    sim = device()
    arm = PiperArm(BusConfig(interface="slcan", channel=str(path), reconnect_min_s=0.05,
                             reconnect_max_s=0.4))
    arm.start()
    try:
        wait_for(lambda: arm.latest is not None, 5.0, "feedback over slcan")
        sim.close()  # the pty and its symlink disappear, like a USB adapter pulled out
        wait_for(lambda: not arm.connected, 3.0, "fault reported")
        assert "receive failed" in arm.last_error
        assert arm.latest is None
        time.sleep(1.0)  # several failed reopen attempts
        assert arm.generation == 1 and "cannot open slcan bus" in arm.last_error
        sim = device()
        back = time.monotonic()
        wait_for(lambda: arm.latest is not None and arm.generation == 2, 3.0, "reconnect")
        assert time.monotonic() - back < 0.4 + 0.5  # within the maximum back-off (+ margin)
    finally:
        arm.close()
        sim.close()


def test_control_loop_sends_chunk_points_at_25_hz_and_the_arm_follows(channel: str) -> None:
    sim, trace = start_sim(channel)
    arm, _ = collect(channel)
    # stale_after_s: a loaded machine delaying one feedback cycle must not end this timing test
    loop = ControlLoop(arm, ChunkExecutor(ExecutorConfig(max_speed=(3.0,) * 6 + (0.1,),
                                                         stale_after_s=0.25)),
                       realtime_priority=50)
    loop.start()
    try:
        wait_for(lambda: arm.latest is not None, 5.0, "feedback")
        assert loop.enable() == (True, "motors enabled; holding the measured position")
        target = (0.5, 0.8, -0.6, 0.3, -0.2, 0.4, 0.04)
        n = 50
        points = [[s + (t - s) * min(1.0, k / 25) for s, t in zip(START, target, strict=True)]
                  for k in range(n)]
        stamp = time.time() + 0.1
        loop.submit_chunk(JOINT_NAMES, [k / 25 for k in range(n)], points, stamp)
        wait_for(lambda: loop.executor.mode == "hold", 4.0, "chunk played out")
        sent = [t for t in loop.send_times if stamp - 1e-4 <= t < stamp + n / 25]
        assert len(sent) == n
        errors = [abs(b - a - 0.04) * 1000 for a, b in zip(sent, sent[1:], strict=False)]
        assert statistics.median(errors) < 2.0, errors
        lateness = [t - (stamp + k / 25) for k, t in enumerate(sent)]
        assert statistics.median(lateness) < 0.002 and min(lateness) >= 0.0  # never early
        # ...and each reached the simulated arm, in order, soon after its due time
        last_due = stamp + (n - 1) / 25  # the hold after it is due 40 ms later
        received = [t for t in trace.times(0x155) if stamp - 0.001 <= t < last_due + 0.03]
        assert len(received) == n
        assert statistics.median(r - s for r, s in zip(received, sent, strict=True)) < 0.005
        wait_for(lambda: max(abs(a - b) for a, b in zip(arm.latest.positions, target,
                                                         strict=True)) < 1e-4,
                 3.0, "arm reached the chunk's last point")
    finally:
        loop.close()
        arm.close()
        sim.close()


def test_teleop_leader_is_observed_and_blocks_commanding(channel: str) -> None:
    leader = ScriptedLeader()
    sim, trace = start_sim(channel, leader=leader)
    labels: list = []
    arm = PiperArm(BusConfig(interface="virtual", channel=channel), on_leader=labels.append)
    arm.start()
    loop = ControlLoop(arm, ChunkExecutor())
    loop.start()
    try:
        wait_for(lambda: len(labels) > 100, 5.0, "leader samples")
        assert arm.teleop_active()
        ok, message = loop.enable()
        assert not ok and "teleop is active" in message
        time.sleep(0.3)
        assert trace.times(0x155) == [] and trace.times(0x471) == []  # the driver sent nothing
        # labels are what the leader commanded: the follower's feedback trails them
        q = labels[-1].positions
        assert all(lo - 1e-9 <= v <= hi + 1e-9 for v, lo, hi in
                   zip(q, (-0.5, 0.9, -1.5, -0.6, -0.4, -0.8, 0.005),
                       (0.5, 1.5, -0.9, 0.6, 0.4, 0.8, 0.065), strict=True))
    finally:
        loop.close()
        arm.close()
        sim.close()
