"""contact_mic_node capturing from a real JACK server through PortAudio, in its own process."""

from __future__ import annotations

import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from audio_vla_core.ros import qos
from audio_vla_core.ros.conversions import msg_to_audio
from audio_vla_msgs.msg import AudioChunk
from support.graph import diagnostics_of
from support.jack import PERIOD, PRIORITY
from support.processes import wait_for

NODE = str(Path(sys.executable).parent / "contact_mic_node")
BLOCK = 1764


def start_node(spawn, *params: str):
    args = [a for p in params for a in ("-p", p)]
    return spawn([NODE, "--ros-args", "-p", "device:=system", *args], name="contact_mic")


def test_five_seconds_of_capture_are_complete_and_evenly_stamped(spawn, probe, jack_server):
    chunks = probe.subscribe(AudioChunk, "/contact_mic/audio", qos.AUDIO)
    diagnostics = diagnostics_of(probe, "contact_mic")
    node = start_node(spawn)
    wait_for(lambda: len(chunks) >= 1, 15, "first audio chunk", on_fail=node.output)
    time.sleep(5.5)
    msgs = list(chunks.messages)
    assert len(msgs) >= 5 * 25
    for m in msgs:
        assert (m.sample_rate, m.channels, m.frames, len(m.data)) == (44100, 2, BLOCK, 2 * BLOCK)
    firsts = np.array([m.first_frame for m in msgs])
    jumps = np.diff(firsts)
    assert np.all(jumps == BLOCK), (
        f"jumps {jumps[jumps != BLOCK]} at {np.flatnonzero(jumps != BLOCK)}"
    )
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs])
    steps_ms = np.diff(stamps) / 1e6
    assert np.all(np.abs(steps_ms - 40.0) <= 1.0), (
        f"stamp steps {steps_ms.min():.3f}..{steps_ms.max():.3f} ms"
    )
    span_s = (stamps[-1] - stamps[0]) / 1e9
    assert (len(msgs) - 1) / span_s == pytest.approx(25.0, abs=0.05)
    # Stamps are capture times: in the past, but by no more than a block plus scheduling. The
    # median, because a stall of the shared machine (a JACK xrun) delays a few chunks, not all.
    arrivals_ns = (np.array(chunks.arrivals[: len(msgs)]) - time.monotonic()) * 1e9 + time.time_ns()
    age_ms = np.median(arrivals_ns - stamps) / 1e6
    assert 40.0 <= age_ms < 100.0, f"chunks arrive a median {age_ms:.1f} ms after their first frame"
    diag = wait_for(diagnostics, 5, "contact_mic diagnostics")
    assert diag["state"] == "capturing" and diag["gaps"] == "0" and diag["overflows"] == "0"
    assert diag["gaps_unflagged"] == "0"
    assert float(diag["rate_hz"]) == pytest.approx(25.0, abs=2.0)
    assert diag["rms_dbfs_ch0"] == "-inf"  # the dummy server captures silence


def realtime_allowed() -> bool:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except (PermissionError, OSError):
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


JACK_CLIENT = f"SCHED_FIFO {PRIORITY - 5}"  # what jackd gives its clients' process threads


@pytest.mark.skipif(not realtime_allowed(), reason="SCHED_FIFO is not permitted here")
@pytest.mark.parametrize(
    ("priority", "scheduling"),
    [
        ("80", "SCHED_FIFO 80"),
        ("3", JACK_CLIENT),  # never lowered
        ("0", JACK_CLIENT),  # left as JACK set it
    ],
)
def test_capture_thread_gets_the_realtime_priority(spawn, probe, jack_server, priority, scheduling):
    diagnostics = diagnostics_of(probe, "contact_mic")
    node = start_node(spawn, f"realtime_priority:={priority}")
    diag = wait_for(
        lambda: (d := diagnostics()) and d.get("capture_thread") and d,
        15,
        "diagnostics with the capture thread's scheduling",
        on_fail=node.output,
    )
    assert diag["capture_thread"] == scheduling
    wait_for(lambda: f"capture thread: {scheduling}" in node.output(), 5, "the log line")
    assert "not SCHED_FIFO" not in node.output()


class SignalPlayer:
    """A second JACK client: plays a known signal into the node's PortAudio input ports and
    records the wall-clock time of the JACK cycle in which the signal starts."""

    def __init__(self, signal: np.ndarray) -> None:
        import jack

        self.signal = signal
        self.client = jack.Client("signal_player", no_start_server=True)
        self.ports = [self.client.outports.register(f"out_{i}") for i in range(signal.shape[1])]
        self.position = 0
        self.go = threading.Event()  # set once connected: the signal starts on both channels
        self.start_wall_ns = 0
        self.client.set_process_callback(self._process)

    def _process(self, frames: int) -> None:
        outputs = [port.get_array() for port in self.ports]
        for out in outputs:
            out[:] = 0.0
        if not self.go.is_set():
            return
        if self.position == 0:
            since_cycle = self.client.frames_since_cycle_start
            self.start_wall_ns = time.time_ns() - since_cycle * 10**9 // 44100
        chunk = self.signal[self.position : self.position + frames]
        for k, out in enumerate(outputs):
            out[: len(chunk)] = chunk[:, k]
        self.position += frames

    def connect_to_portaudio(self) -> None:
        inputs = [
            p
            for p in self.client.get_ports(is_audio=True, is_input=True)
            if p.name.startswith("PortAudio")
        ]
        assert len(inputs) == 2, [p.name for p in inputs]
        for out, inp in zip(self.ports, inputs, strict=True):
            self.client.connect(out, inp)

    def close(self) -> None:
        self.client.deactivate()
        self.client.close()


def test_known_signal_arrives_intact_and_on_time(spawn, probe, jack_server):
    rng = np.random.default_rng(7)
    signal = rng.uniform(-0.9, 0.9, size=(3 * 44100, 2)).astype(np.float32)
    signal[0] = [0.5, -0.5]  # a non-zero first frame marks the onset on both channels
    chunks = probe.subscribe(AudioChunk, "/contact_mic/audio", qos.AUDIO)
    # Activated first: a client joining the graph can hold up the cycles of those after it.
    player = SignalPlayer(signal)
    player.client.activate()
    try:
        node = start_node(spawn)
        wait_for(lambda: len(chunks) >= 10, 15, "capture running", on_fail=node.output)
        player.connect_to_portaudio()
        player.go.set()
        wait_for(lambda: player.position >= len(signal), 10, "signal played")
        time.sleep(0.3)
    finally:
        player.close()

    msgs = sorted(chunks.messages, key=lambda m: m.first_frame)
    audio = np.concatenate([msg_to_audio(m) for m in msgs])
    assert np.all(np.diff([m.first_frame for m in msgs]) == BLOCK)
    onset = int(np.flatnonzero(np.any(audio != 0.0, axis=1))[0])
    np.testing.assert_array_equal(audio[onset : onset + len(signal)], signal)
    assert not np.any(audio[onset + len(signal) :])

    # On time: the onset's stamp (chunk stamp + offset within the chunk) against the JACK cycle.
    chunk = msgs[onset // BLOCK]
    stamp_ns = chunk.header.stamp.sec * 10**9 + chunk.header.stamp.nanosec
    onset_ns = stamp_ns + (onset % BLOCK) * 10**9 // 44100
    # A signal injected into JACK cycle N is delivered with the capture data of that cycle,
    # whose ADC time is one period before the cycle started.
    error_ms = (onset_ns - player.start_wall_ns) / 1e6 + PERIOD / 44.1
    print(f"onset stamp error {error_ms:+.2f} ms")
    assert abs(error_ms) <= 2.0, f"onset stamped {error_ms:+.2f} ms off its capture time"


@pytest.mark.parametrize(
    ("param", "message"),
    [
        (
            "sample_rate:=48000",
            "cannot capture 2 ch at 48000 Hz; it supports 1-2 channels at 44100 Hz",
        ),
        ("channels:=4", "cannot capture 4 ch at 44100 Hz; it supports 1-2 channels at 44100 Hz"),
    ],
)
def test_unsupported_settings_name_what_the_device_can_do(spawn, jack_server, param, message):
    node = start_node(spawn, param)
    assert node.wait(timeout=20) == 2
    out = node.output()
    assert message in out and "[0] system (JACK Audio Connection Kit, 2 in)" in out
    assert "Traceback" not in out


def test_unknown_device_lists_the_inputs(spawn, jack_server):
    node = spawn([NODE, "--ros-args", "-p", "device:=focusrite"], name="contact_mic")
    assert node.wait(timeout=20) == 2
    out = node.output()
    assert "no input device matches 'focusrite'; input devices: [0] system" in out
    assert "Traceback" not in out


@pytest.mark.slow
def test_device_loss_is_reported_and_the_device_reopened(spawn, probe, jack_server):
    chunks = probe.subscribe(AudioChunk, "/contact_mic/audio", qos.AUDIO)
    diagnostics = diagnostics_of(probe, "contact_mic")
    node = start_node(spawn)
    wait_for(lambda: len(chunks) >= 10, 15, "capture running", on_fail=node.output)
    jack_server.stop()
    wait_for(
        lambda: (d := diagnostics()) and d["state"] == "reopening",
        10,
        "diagnostics reporting the lost device",
        on_fail=node.output,
    )
    assert diagnostics()["level"] == bytes([2])  # ERROR
    outage_start = len(chunks)
    time.sleep(1.0)
    jack_server.start()
    wait_for(
        lambda: len(chunks) >= outage_start + 25,
        20,
        "capture after the server returned",
        on_fail=node.output,
    )
    out = node.output()
    assert "reopening" in out and "reopened device 'system'" in out
    msgs = list(chunks.messages)
    jumps = [
        (a, b)
        for a, b in zip(msgs, msgs[1:], strict=False)
        if b.first_frame - a.first_frame != BLOCK
    ]
    assert len(jumps) == 1, "the outage shows as exactly one jump in first_frame"
    before, after = jumps[0]
    outage_s = (after.first_frame - before.first_frame) / 44100
    stamp_gap_s = (after.header.stamp.sec - before.header.stamp.sec) + (
        after.header.stamp.nanosec - before.header.stamp.nanosec
    ) / 1e9
    assert outage_s == pytest.approx(stamp_gap_s, abs=0.05)
    assert outage_s > 1.0
    wait_for(lambda: diagnostics()["state"] == "capturing", 5, "diagnostics back to capturing")
    assert int(diagnostics()["lost_frames"]) > 44100
