"""sim_node and the real piper_driver_node as separate processes over the SLCAN pty: the driver
commands the MuJoCo arm; cameras, contact audio and the scale publish like the sensor nodes."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
from sensor_msgs.msg import CompressedImage, Image, JointState
from std_srvs.srv import Trigger

from audio_vla_core.nodes.scale import READINGS
from audio_vla_core.ros import qos
from audio_vla_core.ros.conversions import msg_to_audio
from audio_vla_msgs.msg import AudioChunk, ScaleReading
from support.processes import wait_for

PARAMS = Path(__file__).resolve().parents[2] / "ros2_ws" / "params"


def start_world(spawn, tmp_path: Path, *params: str):
    link = tmp_path / "piper"
    cmd = ["sim_node", "--ros-args", "--params-file", str(PARAMS / "workcell.yaml"),
           "-p", f"slcan:={link}", "-p", "camera_fps:=10.0"]
    for p in params:
        cmd += ["-p", p]
    proc = spawn(cmd, name="sim_node")
    wait_for(lambda: link.is_symlink() or proc.poll() is not None, 60.0, "the SLCAN link",
             on_fail=proc.output)
    assert proc.poll() is None, proc.output()
    return proc, link


def test_driver_commands_the_mujoco_arm_and_sensors_publish(spawn, probe, tmp_path):
    proc, link = start_world(spawn, tmp_path)
    audio = probe.subscribe(AudioChunk, "/contact_mic/audio", qos.AUDIO)
    truth = probe.subscribe(JointState, "/sim/joint_states", 10)
    images = {cam: probe.subscribe(Image, f"/cameras/{cam}/image_raw")
              for cam in ("third_person", "wrist")}
    jpeg = probe.subscribe(CompressedImage, "/cameras/wrist/image_raw/compressed")
    driver = spawn(["piper_driver_node", "--ros-args", "--params-file",
                    str(PARAMS / "piper_driver.yaml"), "-p", "interface:=slcan",
                    "-p", f"channel:={link}", "-p", "realtime_priority:=0",
                    "-p", "stale_feedback_s:=0.25"], name="piper_driver_node")
    states = probe.subscribe(JointState, "/piper/joint_states")
    wait_for(lambda: len(states) > 20 and len(truth) > 5 and len(audio) >= 10, 30.0,
             "driver joint states, MuJoCo joint states and audio",
             on_fail=lambda: proc.output() + driver.output())

    # Contact-mic format and timing: 1764 frames, contiguous, 40 ms apart; silent at rest.
    chunks = list(audio.messages)
    assert {(c.sample_rate, c.channels, c.frames) for c in chunks} == {(44100, 2, 1764)}
    assert [c.first_frame - chunks[0].first_frame for c in chunks] == \
        [1764 * k for k in range(len(chunks))]
    stamps = [c.header.stamp.sec + c.header.stamp.nanosec * 1e-9 for c in chunks]
    assert np.allclose(np.diff(stamps), 0.04, atol=1e-6)
    assert abs(stamps[-1] - time.time()) < 1.0
    assert not any(np.any(msg_to_audio(c)) for c in chunks)

    wait_for(lambda: all(len(r) for r in images.values()) and len(jpeg), 20.0, "camera frames")
    frame = images["third_person"].messages[-1]
    assert (frame.height, frame.width, frame.encoding) == (240, 320, "rgb8")
    assert bytes(jpeg.messages[-1].data[:2]) == b"\xff\xd8"

    # The real driver enables the arm and commands joint 1; MuJoCo's joint follows.
    response = probe.call(Trigger, "/piper/enable", Trigger.Request(), timeout=10.0)
    assert response.success, response.message
    command = probe.node.create_publisher(JointState, "/piper/joint_command", 10)
    wait_for(lambda: command.get_subscription_count() > 0, 10.0, "the driver's command topic")
    start = truth.messages[-1].position[0]
    goal = start + 0.4

    def commanded_and_reached() -> bool:
        # Streamed like a leader's setpoints: a simulator stalled by a busy machine makes the
        # driver's feedback stale, and the driver then drops its setpoint (counted) and holds.
        command.publish(JointState(name=["joint1"], position=[goal]))
        return abs(truth.messages[-1].position[0] - goal) < 0.01

    wait_for(commanded_and_reached, 15.0,
             "MuJoCo's joint1 at the commanded target",
             on_fail=lambda: f"joint1 {truth.messages[-1].position[0]:.4f}, goal {goal:.4f}")
    # The driver's report comes over SLCAN, a separate path from /sim/joint_states that may
    # trail it on a busy machine; it must arrive, not arrive first.
    wait_for(lambda: abs(states.messages[-1].position[0] - goal) < 0.01, 5.0,
             "the driver reporting joint1 at the target",
             on_fail=lambda: f"driver joint1 {states.messages[-1].position[0]:.4f}")
    assert proc.poll() is None and driver.poll() is None


def test_s5go_publishes_the_scale_like_scale_node(spawn, probe, tmp_path):
    start_world(spawn, tmp_path, "task:=S5GO", "camera_fps:=0.0")
    readings = probe.subscribe(ScaleReading, "/scale/reading", READINGS)
    wait_for(lambda: len(readings) >= 5, 30.0, "scale readings")
    last = readings.messages[-1]
    assert last.raw_unit == "g" and last.header.frame_id == "scale"
    assert 200.0 < last.grams < 250.0  # the bowl (180 g) and 45 g of oats


def test_a_stalled_simulation_catches_up_with_the_wall_clock(spawn, probe, tmp_path):
    """A busy machine stops the simulator for a moment; its stamps must come back to the wall
    clock, or every node downstream would see stale inputs for the rest of the run."""
    proc, _ = start_world(spawn, tmp_path, "camera_fps:=0.0")
    audio = probe.subscribe(AudioChunk, "/contact_mic/audio", qos.AUDIO)

    def lag() -> float:
        last = audio.messages[-1]
        return time.time() - (last.header.stamp.sec + last.header.stamp.nanosec * 1e-9 + 0.04)

    wait_for(lambda: len(audio) >= 10 and lag() < 0.1, 30.0, "live audio")
    os.kill(proc.popen.pid, signal.SIGSTOP)
    time.sleep(0.5)
    os.kill(proc.popen.pid, signal.SIGCONT)
    wait_for(lambda: lag() < 0.1, 5.0, "stamps back with the wall clock",
             on_fail=lambda: f"audio ends {lag():.3f} s before now")
    frames = [c.first_frame for c in audio.messages]
    assert np.all(np.diff(frames) == 1764), "audio lost while catching up"


def test_missing_slcan_parameter_is_one_line(spawn, tmp_path, ros_env):
    env = dict(ros_env)
    proc = spawn(["sim_node", "--ros-args", "--params-file", str(PARAMS / "workcell.yaml")],
                 name="sim_node", env=env)
    assert proc.wait(30) == 2
    lines = [line for line in proc.output().splitlines() if line.startswith("error:")]
    assert lines and "parameter 'slcan' is required" in lines[0]

