"""scale_node in its own process, reading a scale behind a pty: readings, diagnostics, tare,
unplug and reconnect, start-up errors."""

from __future__ import annotations

import subprocess
import time

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from std_srvs.srv import Trigger
from tcr_support import node_cmd

from audio_vla_core.nodes.scale import READINGS
from audio_vla_msgs.msg import ScaleReading
from support.graph import diagnostics_of
from support.processes import wait_for

CYCLE = ["ST,GS,+ 0.1000 kg", "US,GS,+  99.50 g", "ST,GS,+ 100.0\x7f g", "ST,GS,+ 100.00 g"]


def stamp_s(msg: ScaleReading) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_readings_diagnostics_and_tare(spawn, probe, pty_scale) -> None:
    scale = pty_scale(lambda n: CYCLE[n % 4], rate_hz=40)
    readings = probe.subscribe(ScaleReading, "/scale/reading", READINGS)
    diagnostics = diagnostics_of(probe, "/scale")
    node = spawn(node_cmd("scale", f"port:={scale.path}", "diagnostics_period:=0.5"),
                 name="scale_node")
    wait_for(lambda: len(readings) >= 30, 15, "30 readings", on_fail=node.output)
    msgs = list(readings.messages)
    assert {(round(m.grams, 6), m.stable, m.raw_unit) for m in msgs} == {
        (100.0, True, "kg"), (99.5, False, "g"), (100.0, True, "g")}
    assert all(m.header.frame_id == "scale" for m in msgs)
    stamps = [stamp_s(m) for m in msgs]
    assert stamps == sorted(stamps) and abs(time.time() - stamps[-1]) < 1.0
    diag = wait_for(lambda: (d := diagnostics()) and int(d["rejected"]) > 0 and d, 5,
                    "diagnostics counting the corrupt line")
    assert diag["state"] == "reading" and diag["level"] == DiagnosticStatus.WARN
    assert "malformed" in diag["last_rejection"]
    assert diag["rejected_by_reason"] == f"malformed: {diag['rejected']}"
    assert float(diag["rate_hz"]) == pytest.approx(30.0, abs=8.0)  # 3 of 4 lines are weights

    reply = probe.call(Trigger, "/scale/tare", Trigger.Request())
    assert reply.success, reply.message
    assert reply.message.startswith("tare 100.000 g")
    count = len(readings)
    wait_for(lambda: len(readings) > count + 10, 5, "readings after the tare")
    tared = {(round(m.grams, 6), m.stable) for m in list(readings.messages)[count + 2:]}
    assert tared == {(0.0, True), (-0.5, False)}


def test_unplug_is_reported_and_reading_resumes(spawn, probe, pty_scale) -> None:
    scale = pty_scale(lambda n: "ST,GS,+  5.00 g", rate_hz=40)
    readings = probe.subscribe(ScaleReading, "/scale/reading", READINGS)
    diagnostics = diagnostics_of(probe, "/scale")
    node = spawn(node_cmd("scale", f"port:={scale.path}", "diagnostics_period:=0.3",
                          "reopen_backoff_max:=0.5"), name="scale_node")
    wait_for(lambda: len(readings) >= 5, 15, "readings", on_fail=node.output)
    scale.unplug()
    down = wait_for(lambda: (d := diagnostics()) and d["state"] == "disconnected" and d, 5,
                    "diagnostics saying the scale is gone", on_fail=node.output)
    assert down["level"] == DiagnosticStatus.ERROR and down["disconnects"] == "1"
    assert down["last_loss"].startswith("read failed")
    time.sleep(0.5)
    count = len(readings)
    scale.plug()
    wait_for(lambda: len(readings) > count + 5, 8, "readings after re-plugging",
             on_fail=node.output)
    up = wait_for(lambda: (d := diagnostics()) and d["state"] == "reading" and d, 5,
                  "diagnostics saying the scale is back")
    assert up["reconnects"] == "1" and up["level"] != DiagnosticStatus.ERROR
    assert "scale lost" in node.output() and "reconnected to" in node.output()


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (("port:=/dev/no-such-scale",), "error: cannot open scale port /dev/no-such-scale: "
                                        "No such file or directory"),
        (("port:=/dev/null", "format:=xx"), "error: node 'scale': unknown scale format 'xx'"),
        ((), "error: node 'scale': parameter 'port' is empty"),
    ],
)
def test_start_up_errors_are_one_line(ros_env, params, message) -> None:
    done = subprocess.run(node_cmd("scale", *params), env=ros_env, capture_output=True,
                          text=True, timeout=30)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [done.stderr.strip()]
    assert done.stderr.startswith(message), done.stderr
