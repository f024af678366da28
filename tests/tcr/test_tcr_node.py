"""tcr_node end to end, in its own process: EAWM from camera frames, S5GO from scale_node reading
a pty scale, episode services, live scores and the final score kept for late subscribers."""

from __future__ import annotations

import re
import signal
import threading
from collections.abc import Iterator

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import Image
from tcr_boards import Arm, Scene, draw_marks, eraser_over_ink, render_board, to_camera, wipe_left
from tcr_support import node_cmd

from audio_vla_core.ros import qos
from audio_vla_core.ros.conversions import image_to_msg
from audio_vla_core.ros.qos import TCR_FINAL, TCR_LIVE
from audio_vla_msgs.msg import TcrScore
from audio_vla_msgs.srv import StartEpisode, StopEpisode
from support.graph import diagnostics_of
from support.processes import wait_for

IMAGES = "/cameras/third_person/image_raw"


class Camera:
    """Publishes the current frame at 15 Hz from the test process, as a camera node would."""

    def __init__(self, probe, frame: np.ndarray, encoding: str = "rgb8") -> None:
        self.frame, self.encoding = frame, encoding
        self._pub = probe.node.create_publisher(Image, IMAGES, qos.IMAGE)
        self._clock = probe.node.get_clock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(1 / 15):
            self._pub.publish(image_to_msg(self.frame, self._clock.now().to_msg(), "board",
                                           self.encoding))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)


@pytest.fixture
def camera(probe) -> Iterator:
    cameras: list[Camera] = []

    def make(frame: np.ndarray, encoding: str = "rgb8") -> Camera:
        cameras.append(Camera(probe, frame, encoding))
        return cameras[-1]

    yield make
    for c in cameras:
        c.close()


def start(probe, task: str) -> StartEpisode.Response:
    return probe.call(StartEpisode, "/tcr/start_episode",
                      StartEpisode.Request(task=task, instruction="do it", operator_name="ann"))


def stop(probe, success: bool = False) -> StopEpisode.Response:
    return probe.call(StopEpisode, "/tcr/stop_episode", StopEpisode.Request(success=success))


def settles_at(live, value: float, tolerance: float, after: int):
    """The latest live score, once the last three since index ``after`` are near ``value``."""

    def check():
        recent = list(live.messages)[after:][-3:]
        if len(recent) == 3 and all(abs(m.tcr - value) <= tolerance for m in recent):
            return recent[-1]
        return None

    return check


def test_eawm_episode_from_camera_frames(spawn, probe, camera) -> None:
    labels = draw_marks(seed=4)
    erased30, truth30 = wipe_left(labels, 0.3)
    erased60, truth60 = wipe_left(labels, 0.6)
    before = to_camera(render_board(labels), Scene(seed=1))
    live = probe.subscribe(TcrScore, "/tcr/score/live", TCR_LIVE)
    node = spawn(node_cmd("tcr", "baseline_frames:=3", "max_image_rate:=10.0",
                          "live_period:=0.2"), name="tcr_node")
    cam = camera(before)
    reply = start(probe, "EAWM")
    assert reply.accepted, reply.message
    assert re.fullmatch(r"\d{8}-\d{6}-eawm-[0-9a-f]{4}", reply.episode_id)
    assert reply.message == (f"scoring EAWM (erase all whiteboard marks (whiteboard camera)) "
                             f"from {IMAGES}")
    baseline = wait_for(lambda: next((m for m in reversed(list(live.messages)) if m.target > 0),
                                     None), 15, "a baseline", on_fail=node.output)
    assert baseline.tcr == 0 and baseline.target == pytest.approx(labels.astype(bool).sum() / 100,
                                                                 rel=0.05)
    cam.frame = to_camera(render_board(labels, erased30, (eraser_over_ink(labels, erased30),)),
                          Scene(seed=2))
    seen = wait_for(settles_at(live, truth30, 0.03, len(live)), 10, "30 % erased",
                    on_fail=node.output)
    assert (seen.task, seen.episode_id, seen.success) == ("EAWM", reply.episode_id, False)
    cam.frame = to_camera(render_board(labels, erased30), Scene(seed=3), arm=Arm((120, 250), 110))
    wait_for(settles_at(live, truth30, 0.03, len(live) + 3), 10, "30 % under the arm")
    cam.frame = to_camera(render_board(labels, erased60), Scene(seed=4))
    wait_for(settles_at(live, truth60, 0.03, len(live)), 10, "60 % erased")

    done = stop(probe, success=True)
    assert done.accepted and done.episode_id == reply.episode_id
    assert done.message.startswith("EAWM: progress ") and "operator says success" in done.message
    # A subscriber that joins after the episode still gets its final score (transient local).
    final = probe.subscribe(TcrScore, "/tcr/score", TCR_FINAL)
    msg = wait_for(lambda: final.messages and final.messages[-1], 5, "the final score")
    assert (msg.task, msg.episode_id) == ("EAWM", reply.episode_id)
    assert msg.tcr == pytest.approx(truth60, abs=0.03) and not msg.success
    assert msg.progress == pytest.approx(msg.tcr * msg.target, rel=1e-4)
    assert msg.header.stamp.sec > 0


def test_s5go_episode_from_a_scale_node(spawn, probe, pty_scale) -> None:
    weight = {"line": "ST,GS,+ 101.20 g"}
    scale = pty_scale(lambda n: weight["line"], rate_hz=25)
    final = probe.subscribe(TcrScore, "/tcr/score", TCR_FINAL)
    live = probe.subscribe(TcrScore, "/tcr/score/live", TCR_LIVE)
    diagnostics = diagnostics_of(probe, "/tcr")
    spawn(node_cmd("scale", f"port:={scale.path}"), name="scale_node")
    node = spawn(node_cmd("tcr", "live_period:=0.2", "tolerance_grams:=0.5",
                          "diagnostics_period:=0.2"), name="tcr_node")
    reply = start(probe, "s5go")
    assert reply.accepted, reply.message
    assert reply.message.endswith("from /scale/reading")
    # Scores come before the first reading does ("no settled scale reading", progress 0): the
    # start weight is taken once tcr_node has heard the scale.
    wait_for(lambda: (d := diagnostics()) and d.get("episode_id") == reply.episode_id
             and int(d["scale_readings"]) > 0 and d.get("note") == "", 10,
             "tcr_node scoring from the settled start weight",
             on_fail=lambda: f"{diagnostics()}\n{node.output()}")
    assert any(m.target == 5.0 and m.progress == 0 and m.episode_id == reply.episode_id
               for m in list(live.messages))
    weight["line"] = "US,GS,+  60.00 g"  # the spoon presses on the bowl: ignored
    wait_for(lambda: len(live) > 8, 5, "live scores while unsettled")
    assert all(m.progress == 0 for m in live.messages)
    weight["line"] = "ST,GS,+  96.40 g"
    wait_for(settles_at(live, 4.8 / 5, 1e-4, len(live)), 5, "4.8 g scooped")
    done = stop(probe)
    assert done.accepted and "success" in done.message
    msg = wait_for(lambda: final.messages and final.messages[-1], 5, "the final score")
    assert (msg.task, msg.episode_id, msg.target) == ("S5GO", reply.episode_id, 5.0)
    assert msg.progress == pytest.approx(4.8, abs=1e-4) and msg.success
    assert msg.tcr == pytest.approx(0.96, abs=1e-4)


def test_episode_services_refuse_what_cannot_be_done(spawn, probe, camera) -> None:
    diagnostics = diagnostics_of(probe, "/tcr")
    node = spawn(node_cmd("tcr", "diagnostics_period:=0.3"), name="tcr_node")
    refused = start(probe, "pour")
    assert not refused.accepted and refused.message == "unknown task 'pour'; known: EAWM, S5GO"
    nothing = stop(probe)
    assert not nothing.accepted and nothing.message == "no episode is running"
    first = start(probe, "EAWM")
    second = start(probe, "S5GO")
    assert first.accepted and not second.accepted
    assert second.message == f"episode {first.episode_id} is running; stop it first"
    camera(np.zeros((48, 64), np.uint8), encoding="mono8")
    diag = wait_for(lambda: (d := diagnostics()) and int(d.get("frames_rejected", 0)) > 0 and d,
                    10, "rejected mono8 frames", on_fail=node.output)
    assert diag["level"] == DiagnosticStatus.WARN and "'mono8' carries no marker" in diag["message"]
    done = stop(probe)
    assert done.accepted and done.episode_id == first.episode_id
    assert done.message.startswith("EAWM: progress 0.00 / 0.00 cm^2, TCR 0.000, no success")


def test_autostart_scores_without_services_and_reports_the_final_score_at_shutdown(
        spawn, probe) -> None:
    live = probe.subscribe(TcrScore, "/tcr/score/live", TCR_LIVE)
    final = probe.subscribe(TcrScore, "/tcr/score", TCR_FINAL)
    node = spawn(node_cmd("tcr", "autostart_task:=S5GO", "live_period:=0.2"), name="tcr_node")
    wait_for(lambda: len(live) >= 2, 15, "live scores with no service call",
             on_fail=node.output)
    assert live.messages[-1].task == "S5GO" and live.messages[-1].target == 5.0
    node.send_signal(signal.SIGINT)
    assert node.wait(10) == 0
    assert "final: S5GO" in node.output()
    # Sent as the node stopped, and acknowledged before its writer went.
    assert [m.task for m in final.messages] == ["S5GO"]
    assert "not acknowledged" not in node.output()


def test_an_unknown_autostart_task_is_one_line(spawn) -> None:
    node = spawn(node_cmd("tcr", "autostart_task:=pour"), name="tcr_node")
    assert node.wait(20) == 2
    out = node.output()
    assert "error: autostart_task: unknown task 'pour'; known: EAWM, S5GO" in out
    assert "Traceback" not in out
