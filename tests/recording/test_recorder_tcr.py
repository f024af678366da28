"""recorder_node with a real tcr_node in the graph: the TCR episode follows the recorder's, the
final score is in the bag and its metadata, and `audio-vla bag info` / `report` show it; a task
the TCR node cannot score is recorded unscored."""

from __future__ import annotations

import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from audio_vla_core.nodes.scale import READINGS
from audio_vla_core.tcr.bags import read_episode
from audio_vla_msgs.msg import ScaleReading
from audio_vla_msgs.srv import StartEpisode, StopEpisode
from support.processes import wait_for

BIN = Path(sys.executable).parent
SCALE = "/scale/reading"


class Scale:
    """Settled readings at 20 Hz from the test process, as scale_node would publish them."""

    def __init__(self, probe, grams: float) -> None:
        self.grams = grams
        self._pub = probe.node.create_publisher(ScaleReading, SCALE, READINGS)
        self._clock = probe.node.get_clock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(0.05):
            msg = ScaleReading(grams=self.grams, stable=True, raw_unit="g")
            msg.header.stamp = self._clock.now().to_msg()
            self._pub.publish(msg)

    def subscribers(self) -> int:
        return self._pub.get_subscription_count()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)


@pytest.fixture
def scale(probe):
    s = Scale(probe, 100.0)
    yield s
    s.close()


@pytest.fixture
def graph(spawn, tmp_path, scale):
    tcr = spawn([str(BIN / "tcr_node"), "--ros-args", "-p", "tolerance_grams:=0.5"], name="tcr")
    recorder = spawn(
        [
            str(BIN / "recorder_node"),
            "--ros-args",
            *("-p", f"output_dir:={tmp_path / 'bags'}"),
            *("-p", f"topics:=[{SCALE}]"),
            *("-p", "condition:=seen"),
        ],
        name="recorder",
    )
    # The score topic is recorded without being listed: the report reads it from the bag.
    wait_for(
        lambda: all(f"subscribed to {t}" in recorder.output() for t in (SCALE, "/tcr/score")),
        20,
        "recorder subscriptions",
        on_fail=recorder.output,
    )
    # The TCR node reads the scale before the episode starts (it takes the first settled
    # reading as the start weight), and discovery between the nodes has settled.
    wait_for(lambda: scale.subscribers() == 2, 10, "the TCR node on the scale topic")
    time.sleep(1.0)
    return tcr, recorder


def custom_data(folder: Path) -> dict[str, str]:
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())
    return meta["rosbag2_bagfile_information"]["custom_data"]


def test_episode_is_scored_by_the_tcr_node(graph, probe, scale, tmp_path):
    tcr, recorder = graph
    request = StartEpisode.Request(task="S5GO", instruction="scoop 5 g", operator_name="ada")
    started = probe.call(StartEpisode, "/recorder/start_episode", request)
    assert started.accepted, started.message
    folder = Path(started.message)
    time.sleep(1.0)
    scale.grams = 95.0  # 5 g scooped out of the bowl
    time.sleep(1.0)
    stopped = probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
    assert stopped.accepted and stopped.message.endswith("; TCR 1.0000"), stopped.message

    custom = custom_data(folder)
    tcr_id = custom["audio_vla.tcr_episode_id"]
    assert re.fullmatch(r"\d{8}-\d{6}-s5go-[0-9a-f]{4}", tcr_id)
    assert f"episode {tcr_id}" in tcr.output()
    assert custom["audio_vla.tcr"] == "1.0000" and custom["audio_vla.tcr_success"] == "true"
    assert custom["audio_vla.tcr_progress"] == "5" and custom["audio_vla.tcr_target"] == "5"
    assert custom["audio_vla.tcr_task"] == "S5GO" and "S5GO" in custom["audio_vla.tcr_summary"]
    assert "audio_vla.tcr_note" not in custom

    # The report's path: the final score read back from the bag's /tcr/score by that id.
    result = read_episode(folder)
    assert (result.episode_id, result.tcr, result.success) == (tcr_id, 1.0, True)
    assert (result.method, result.condition, result.operator_success) == ("teleop", "seen", True)

    info = subprocess.run(
        [str(BIN / "audio-vla"), "bag", "info", str(folder)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "audio_vla.tcr: 1.0000" in info and f"audio_vla.tcr_episode_id: {tcr_id}" in info
    report = subprocess.run(
        [str(BIN / "audio-vla"), "report", str(folder), "--out", str(tmp_path / "r"), "--no-chart"],
        capture_output=True,
        text=True,
    )
    assert report.returncode == 0, report.stderr
    assert "100 % (1/1)" in (tmp_path / "r.md").read_text()
    assert "Traceback" not in recorder.output()


def test_a_task_the_tcr_node_refuses_is_recorded_unscored(graph, probe):
    _, recorder = graph
    started = probe.call(StartEpisode, "/recorder/start_episode", StartEpisode.Request(task="pick"))
    assert started.accepted, started.message
    time.sleep(0.5)
    stopped = probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
    assert stopped.accepted and "TCR" not in stopped.message, stopped.message
    custom = custom_data(Path(started.message))
    assert custom["audio_vla.tcr_note"].startswith("TCR refused the episode: unknown task 'pick'")
    assert "audio_vla.tcr_episode_id" not in custom and "audio_vla.tcr" not in custom
    assert "not scored: TCR refused" in recorder.output()
    # The TCR node has no episode left running: the next scored episode starts.
    again = probe.call(StartEpisode, "/recorder/start_episode", StartEpisode.Request(task="S5GO"))
    assert again.accepted and "TCR episode" in recorder.output()
