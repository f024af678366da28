"""piper_driver_node and piper-sim --slcan as separate processes, seen through the ROS graph and
through the frames the simulated arm received (its --trace)."""
from __future__ import annotations

import math
import signal
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from piper_driver.limits import JOINT_NAMES
from piper_driver.nodes.messages import to_time
from support.graph import Received
from support.processes import wait_for
from support.rates import WHOLE_GRAPH_RERUN

PARAMS_FILE = Path(__file__).resolve().parents[2] / "ros2_ws" / "params" / "piper_driver.yaml"
# Tests about something else must not have their commands dropped because a loaded machine
# delayed one feedback cycle past the 50 ms default (the stale test uses the default).
LOAD_TOLERANT = "stale_feedback_s:=0.25"
FAST = "max_joint_speed:=[1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1.0]"  # jumps between chunks unlimited


def driver_diagnostics(received: Received) -> dict[str, str] | None:
    """Key/values of the driver's newest diagnostics (other nodes may share the topic)."""
    for msg in reversed(received.messages):
        for status in msg.status:
            if status.name == "piper_driver: arm":
                return {kv.key: kv.value for kv in status.values}
    return None


def driver_levels(received: Received) -> list[bytes]:
    return [s.level for m in received.messages for s in m.status if s.name == "piper_driver: arm"]


def assert_200_hz(received: Received) -> None:
    """Published at the arm's 200 Hz and stamped at CAN receive. The probe is best effort in a
    test process that may be starved (140/s seen on a loaded runner), and the pty delivers
    frames in bursts (median stamp step 4.2-6.5 ms), so the stamps are only required to rise
    and to span the second they were received in."""
    n0, t0 = len(received), time.monotonic()
    time.sleep(1.0)
    elapsed = time.monotonic() - t0
    rate = (len(received) - n0) / elapsed
    assert 120 <= rate <= 215, f"{rate:.1f} messages/s"
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in received.messages[n0:]]
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False)), "stamps not increasing"
    assert stamps[-1] - stamps[0] == pytest.approx(elapsed, abs=0.3)


def publisher(probe, msg_type, topic: str):
    pub = probe.node.create_publisher(msg_type, topic, 10)
    wait_for(lambda: pub.get_subscription_count() > 0, 15.0, f"driver subscribed to {topic}")
    return pub


def wait_states(probe, count: int = 20, timeout: float = 20.0):
    states = probe.subscribe(JointState, "/piper/joint_states")
    wait_for(lambda: len(states) >= count, timeout, "joint states from the driver")
    return states


def enable(probe) -> None:
    response = probe.call(Trigger, "/piper/enable", Trigger.Request(), timeout=10.0)
    assert response.success, response.message


def chunk_msg(stamp: float, n: int, j4: Callable[[int], float]) -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.stamp = to_time(stamp)
    msg.joint_names = list(JOINT_NAMES)
    for k in range(n):
        p = JointTrajectoryPoint()
        p.positions = [0.0, 0.5, -0.5, j4(k), 0.0, 0.0, 0.02]
        p.time_from_start = Duration(sec=k // 25, nanosec=(k % 25) * 40_000_000)
        msg.points.append(p)
    return msg


@WHOLE_GRAPH_RERUN
def test_joint_states_at_feedback_rate_and_commands_converge(piper_sim, piper_driver,
                                                             probe) -> None:
    sim = piper_sim()
    driver = piper_driver(sim.path, LOAD_TOLERANT, params_file=PARAMS_FILE)
    states = wait_states(probe)
    diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics")
    assert_200_hz(states)
    msg = states.messages[-1]
    assert list(msg.name) == list(JOINT_NAMES)
    assert abs(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9 - time.time()) < 0.5

    enable(probe)
    command = publisher(probe, JointState, "/piper/joint_command")
    command.publish(JointState(name=["joint1", "joint2", "gripper"], position=[0.5, 0.8, 0.03]))
    goal = (0.5, 0.8, 0.0, 0.0, 0.0, 0.0, 0.03)
    wait_for(lambda: max(abs(a - b) for a, b in zip(states.messages[-1].position, goal,
                                                    strict=True)) < 2e-5,
             10.0, "joint states converged on the command",
             on_fail=lambda: str(states.messages[-1].position))
    sent = sim.sent()
    assert sent[0].can_id == 0x471 and sent[0].data == bytes.fromhex("0702000000000000")
    assert {s.can_id for s in sent} == {0x471, 0x151, 0x155, 0x156, 0x157, 0x159}
    # The drivers' enabled flags come in their low-speed frames, which can trail the enable.
    values = wait_for(
        lambda: (v := driver_diagnostics(diagnostics) or {}).get("executor_mode") == "setpoint"
        and v.get("motors_enabled") == "True" and v,
        5.0, "diagnostics of the setpoint being held by enabled motors",
        on_fail=lambda: str(driver_diagnostics(diagnostics)))
    assert values["connected"] == "True"
    assert 120 < float(values["rate_hz 0x2A5 JointFeedback"]) < 230
    assert driver.poll() is None


def test_chunks_run_on_time_and_a_newer_chunk_takes_over_at_the_right_index(
        piper_sim, piper_driver, probe) -> None:
    sim = piper_sim("--enabled", "--driver-info-hz", "0")
    piper_driver(sim.path, FAST, LOAD_TOLERANT)
    wait_states(probe)
    enable(probe)
    chunks = publisher(probe, JointTrajectory, "/policy/action_chunk")
    stamp_a = time.time() + 0.3
    chunks.publish(chunk_msg(stamp_a, 50, lambda k: -1.0 + 0.01 * k))
    time.sleep(1.0)
    stamp_b = time.time() - 0.1  # observation 100 ms ago: its first points are already due
    published_b = time.time()
    chunks.publish(chunk_msg(stamp_b, 50, lambda k: 0.5 + 0.01 * k))
    time.sleep(1.0)

    sends = [(t, j4) for t, _, j4 in sim.joint_targets() if t >= stamp_a - 0.01]
    a = [(t, round((j4 + 1.0) / 0.01)) for t, j4 in sends if j4 < 0]
    b = [(t, round((j4 - 0.5) / 0.01)) for t, j4 in sends if j4 >= 0.5]
    # chunk A: every point while it ran, each at its due time
    assert [k for _, k in a] == list(range(len(a))) and len(a) >= 15
    lateness = [t - (stamp_a + 0.04 * k) for t, k in a]
    assert statistics.median(abs(x) for x in lateness) < 0.002, lateness
    periods = [t2 - t1 for (t1, _), (t2, _) in zip(a, a[1:], strict=False)]
    assert statistics.median(abs(p - 0.04) for p in periods) < 0.002
    # chunk B: starts at its first point not yet due on arrival (published + transport
    # latency, under a tick here), sent at that point's due time, then one point per tick
    first_t, first_k = b[0]
    not_due_when_published = math.ceil((published_b - stamp_b) / 0.04)
    assert not_due_when_published <= first_k <= not_due_when_published + 1
    assert abs(first_t - (stamp_b + 0.04 * first_k)) < 0.01
    assert [k for _, k in b] == list(range(first_k, first_k + len(b)))
    assert all(t < first_t for t, _ in a)  # A never again after the switch


def test_stale_feedback_holds_the_last_measured_position(piper_sim, piper_driver, probe) -> None:
    sim = piper_sim("--enabled", "--driver-info-hz", "0")
    driver = piper_driver(sim.path)
    states = wait_states(probe)
    enable(probe)
    chunks = publisher(probe, JointTrajectory, "/policy/action_chunk")
    chunks.publish(chunk_msg(time.time(), 100, lambda k: 0.01 * k))  # 4 s ramp, 0.25 rad/s
    time.sleep(1.0)
    sim.proc.send_signal(signal.SIGUSR1)  # the arm stops reporting
    paused = time.time()
    time.sleep(0.6)
    last_measured = states.messages[-1].position[3]
    sim.proc.send_signal(signal.SIGUSR2)
    time.sleep(0.6)
    sends = [(t, j4) for t, _, j4 in sim.joint_targets()]
    during = [j4 for t, j4 in sends if paused + 0.1 < t < paused + 0.6]
    after = [j4 for t, j4 in sends if t > paused + 0.8]
    assert len(during) >= 8 and len(after) >= 8  # 25 Hz hold commands kept going
    # held at the last measured position (to wire resolution), not the chunk's still-rising value
    assert max(during) - min(during) < 2e-5
    assert during[0] == pytest.approx(last_measured, abs=2e-5)
    assert after == pytest.approx([during[0]] * len(after), abs=2e-5)  # never resumed
    assert "holding the last measured position; chunks and setpoints dropped" in driver.output()


def test_bus_reopens_after_the_device_vanishes_without_stale_commands(
        piper_sim, piper_driver, probe) -> None:
    sim = piper_sim("--enabled", "--driver-info-hz", "0")
    driver = piper_driver(sim.path, "reconnect_max_s:=0.5")
    states = wait_states(probe)
    diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics")
    enable(probe)
    chunks = publisher(probe, JointTrajectory, "/policy/action_chunk")
    chunks.publish(chunk_msg(time.time(), 200, lambda k: 0.3 + 0.005 * k))  # 8 s of motion
    time.sleep(1.0)
    # The device goes away (pty closed). SIGTERM, not SIGKILL: a dangling symlink could point
    # at a pty number another program reuses meanwhile, and the driver would open that.
    sim.proc.send_signal(signal.SIGTERM)
    sim.proc.wait(5.0)
    time.sleep(1.0)
    assert driver.poll() is None
    n = len(states)
    sim2 = piper_sim("--enabled", "--driver-info-hz", "0", "--initial",
                     "0.0,0.2,-0.2,-0.4,0.0,0.0,0.0", path=sim.path)
    wait_for(lambda: len(states) > n + 50, 10.0, "joint states after reconnect")
    time.sleep(0.5)
    assert states.messages[-1].position[3] == pytest.approx(-0.4, abs=1e-5)
    sends = sim2.joint_targets()
    assert sends, "after reconnect the armed driver holds the fresh position"
    assert all(j4 == pytest.approx(-0.4, abs=2e-5) for _, _, j4 in sends)  # no chunk value
    wait_for(lambda: int((driver_diagnostics(diagnostics) or {}).get("connections", 0)) >= 2,
             5.0, "diagnostics of the reconnect")
    values = driver_diagnostics(diagnostics)
    # the chunk went either when feedback stopped (stale) or at the reconnect, whichever came first
    dropped = int(values.get("dropped_on_reconnect", 0)) + int(
        values.get("dropped_on_stale_feedback", 0))
    assert int(values["faults"]) >= 1 and dropped == 1


@WHOLE_GRAPH_RERUN
def test_garbage_frames_and_bad_commands_are_counted_and_logged(piper_sim, piper_driver,
                                                                probe) -> None:
    sim = piper_sim("--garbage-hz", "20")
    driver = piper_driver(sim.path, LOAD_TOLERANT)
    states = wait_states(probe)
    diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics")
    enable(probe)
    command = publisher(probe, JointState, "/piper/joint_command")
    command.publish(JointState(name=["joint1"], position=[math.nan]))
    command.publish(JointState(name=["joint1", "elbow"], position=[0.1, 0.2]))
    command.publish(JointState(name=["joint1"], position=[5.0]))  # beyond +2.618: clamped
    wait_for(lambda: abs(states.messages[-1].position[0] - 2.618) < 2e-5, 10.0,
             "joint1 at its upper limit", on_fail=lambda: str(states.messages[-1].position))
    assert max(j1 for _, j1, _ in sim.joint_targets(0x155)) == pytest.approx(2.618, abs=1e-5)
    time.sleep(1.2)
    values = driver_diagnostics(diagnostics)
    assert int(values["unknown 0x7F0"]) >= 10
    assert int(values["malformed 0x2A5 JointFeedback"]) >= 10
    assert int(values["link_errors"]) >= 10  # the garbled SLCAN lines
    assert values["rejected_not_finite"] == "1" and values["rejected_bad_joint_names"] == "1"
    assert int(values["joints_clamped"]) >= 1
    assert bytes([1]) in driver_levels(diagnostics)  # WARN while new bad frames keep arriving
    assert_200_hz(states)  # feedback unaffected
    log = driver.output()
    assert "joint command rejected: not_finite: joint command contains nan" in log
    assert "ignored unknown CAN id 0x7F0" in log
    assert "target outside the joint limits, clamped: joint1 5.0000 -> [-2.618, 2.618]" in log
    assert "Traceback" not in log


@pytest.mark.parametrize(("param", "message"), [
    ("mode:=teleop", "error: node 'piper_driver': mode must be one of ('control', 'observer')"),
    ("speed_percent:=0", "error: node 'piper_driver': speed_percent must be in 1..100, got 0"),
    ("bitrate:=fast", "error: parameter 'bitrate' of node 'piper_driver' must be an integer"),
    ("bogus:=1", "error: node 'piper_driver' has no parameter 'bogus'"),
    ("enable_on_start:=true -p mode:=observer",
     "error: node 'piper_driver': enable_on_start needs mode 'control'"),
])
def test_bad_parameter_is_one_line_and_exit_code_2(piper_driver, tmp_path, param,
                                                   message) -> None:
    proc = piper_driver(tmp_path / "none", *param.split(" -p "))
    assert proc.wait(20.0) == 2
    out = proc.output()
    assert message in out and "Traceback" not in out


def test_enable_on_start_arms_the_executor_once_feedback_arrives(piper_sim, piper_driver,
                                                                probe) -> None:
    sim = piper_sim("--driver-info-hz", "0")
    piper_driver(sim.path, LOAD_TOLERANT, "enable_on_start:=true")
    states = wait_states(probe)
    diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics")
    wait_for(lambda: (driver_diagnostics(diagnostics) or {}).get("armed") == "True", 10.0,
             "the driver armed itself")
    command = publisher(probe, JointState, "/piper/joint_command")
    command.publish(JointState(name=["joint1"], position=[0.3]))  # no /piper/enable call
    wait_for(lambda: abs(states.messages[-1].position[0] - 0.3) < 1e-4, 10.0,
             "the arm moved to the command", on_fail=lambda: str(states.messages[-1].position))
    sent = sim.sent()
    assert sent[0].can_id == 0x471 and sent[0].data == bytes.fromhex("0702000000000000")


@WHOLE_GRAPH_RERUN
def test_observer_mode_publishes_leader_labels_and_never_commands(piper_sim, piper_driver,
                                                                  probe) -> None:
    sim = piper_sim("--leader", "--driver-info-hz", "0")
    piper_driver(sim.path, "mode:=observer")
    states = wait_states(probe)
    labels = probe.subscribe(JointState, "/teleop/leader_joint_states")
    wait_for(lambda: len(labels) > 50, 10.0, "leader joint states")
    assert_200_hz(labels)
    response = probe.call(Trigger, "/piper/enable", Trigger.Request(), timeout=10.0)
    assert not response.success and response.message == "observer mode never commands"
    command = publisher(probe, JointState, "/piper/joint_command")
    command.publish(JointState(name=["joint1"], position=[0.1]))
    time.sleep(0.5)
    assert sim.sent() == []  # not one frame from the driver
    # the follower tracks the leader: labels lead the measured joint states
    label, state = labels.messages[-1].position, states.messages[-1].position
    assert max(abs(a - b) for a, b in zip(label[:6], state[:6], strict=True)) < 0.1


def test_estop_resume_and_disable_services_reach_the_arm(piper_sim, piper_driver, probe) -> None:
    sim = piper_sim("--driver-info-hz", "0")
    driver = piper_driver(sim.path, LOAD_TOLERANT)
    wait_states(probe)
    diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics")
    enable(probe)
    response = probe.call(Trigger, "/piper/estop", Trigger.Request(), timeout=10.0)
    assert response.success and response.message == "emergency stop sent; call resume, then enable"
    stopped = time.time()
    wait_for(lambda: (driver_diagnostics(diagnostics) or {}).get("arm_status") ==
             "EMERGENCY_STOP", 5.0, "the arm reporting its emergency stop")
    assert bytes([1]) in driver_levels(diagnostics)  # WARN while the arm is stopped
    command = publisher(probe, JointState, "/piper/joint_command")
    command.publish(JointState(name=["joint1"], position=[0.3]))
    time.sleep(0.3)
    assert not [t for t, _, _ in sim.joint_targets(0x155) if t > stopped + 0.01]  # disarmed
    assert "joint command rejected: not_enabled" in driver.output()
    assert probe.call(Trigger, "/piper/resume", Trigger.Request(), timeout=10.0).success
    wait_for(lambda: (driver_diagnostics(diagnostics) or {}).get("arm_status") == "NORMAL", 5.0,
             "the arm back to normal")
    assert probe.call(Trigger, "/piper/disable", Trigger.Request(), timeout=10.0).success
    wait_for(lambda: (driver_diagnostics(diagnostics) or {}).get("motors_enabled") == "False",
             5.0, "motors reported disabled")
    control = [(s.can_id, s.data.hex().upper()) for s in sim.sent() if s.can_id in (0x150, 0x471)]
    assert control == [(0x471, "0702000000000000"), (0x150, "0100000000000000"),
                       (0x150, "0200000000000000"), (0x471, "0701000000000000")]
