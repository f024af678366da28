"""Contact-mic capture: capture-to-publish latency, CPU share, and a soak with lost-frame count.

Starts a JACK dummy server and `contact_mic_node` (with its capture worker), subscribes from
this process and measures, per chunk, the time from the capture of its last frame to its
arrival here. The baseline, measured in the same run on the same server, is a bare PortAudio
callback in this process (no ROS, no worker): the same latency without the node.

    python bench/sensors/bench_contact_mic.py [--duration 600]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from support.jack import JackServer  # noqa: E402

SR, BLOCK = 44100, 1764


def cpu_seconds(pids: list[int]) -> float:
    total = 0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])
        except (OSError, IndexError):
            continue
    return total / os.sysconf("SC_CLK_TCK")


def children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def baseline(seconds: float) -> np.ndarray:
    """Latency of a bare PortAudio callback, measured in a child process (PortAudio's JACK
    client stays registered in a process after its stream closes)."""
    out = subprocess.run(
        [sys.executable, __file__, "--baseline-child", str(seconds)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return np.array(json.loads(out.strip().splitlines()[-1]))


def baseline_child(seconds: float) -> list[float]:
    """In PortAudio's own stream clock: callback time minus the ADC time of the block's last
    frame, i.e. what the sound server adds before any code of ours runs."""
    import sounddevice as sd

    latencies = []

    def on_block(indata, frames, t, status):
        latencies.append((t.currentTime - t.inputBufferAdcTime - frames / SR) * 1e3)

    with sd.InputStream(
        device="system",
        samplerate=SR,
        channels=2,
        dtype="float32",
        blocksize=BLOCK,
        callback=on_block,
    ):
        time.sleep(seconds)
    return latencies


def measure_node(seconds: float) -> dict:
    import rclpy
    from rclpy.node import Node

    from audio_vla_core.ros import qos
    from audio_vla_msgs.msg import AudioChunk

    rclpy.init()
    node = Node("bench_contact_mic")
    latencies: list[float] = []
    firsts: list[int] = []

    def on_chunk(msg):
        now = time.time_ns()
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        latencies.append((now - stamp - msg.frames * 10**9 // SR) / 1e6)
        firsts.append(msg.first_frame)

    node.create_subscription(AudioChunk, "/contact_mic/audio", on_chunk, qos.AUDIO)
    stop = threading.Event()
    spinner = threading.Thread(
        target=lambda: [rclpy.spin_once(node, timeout_sec=0.1) for _ in iter(stop.is_set, True)]
    )
    spinner.start()
    exe = str(Path(sys.executable).parent / "contact_mic_node")
    proc = subprocess.Popen(
        [exe, "--ros-args", "-p", "device:=system"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
    )
    while not latencies:
        time.sleep(0.05)
    time.sleep(1.0)
    pids = [proc.pid, *children(proc.pid)]
    cpu0, t0, n0 = cpu_seconds(pids), time.monotonic(), len(latencies)
    deadline = t0 + seconds
    while time.monotonic() < deadline:
        time.sleep(min(10.0, deadline - time.monotonic()))
        done = time.monotonic() - t0
        print(f"  {done:6.0f} s: {len(latencies) - n0} chunks", flush=True)
    cpu = cpu_seconds(pids) - cpu0
    elapsed = time.monotonic() - t0
    proc.terminate()
    proc.wait(timeout=10)
    stop.set()
    spinner.join()
    node.destroy_node()
    rclpy.shutdown()
    jumps = np.diff(firsts)
    return {
        "latency": np.array(latencies[n0:]),
        "chunks": len(firsts) - n0,
        "expected": elapsed * SR / BLOCK,
        "lost_frames": int(np.sum(jumps[jumps != BLOCK] - BLOCK)),
        "gaps": int(np.sum(jumps != BLOCK)),
        "cpu_share": cpu / elapsed,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=60.0, help="soak length in s (600 = 10 min)")
    p.add_argument("--baseline-child", type=float, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.baseline_child:
        print(json.dumps(baseline_child(args.baseline_child)))
        return
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    server = JackServer(f"audiovla_bench{os.getpid()}")
    server.start()
    os.environ.update(JACK_DEFAULT_SERVER=server.name, JACK_NO_START_SERVER="1")
    try:
        base = baseline(10.0)
        result = measure_node(args.duration)
    finally:
        server.stop()
    lat = result["latency"]
    print(
        f"\ncontact_mic_node, {args.duration:g} s at 44.1 kHz, 1764-frame chunks (JACK dummy, "
        f"10 ms period)"
    )
    print(
        f"  chunks {result['chunks']} (expected {result['expected']:.0f}), gaps {result['gaps']}, "
        f"lost frames {result['lost_frames']}"
    )
    print(
        f"  capture-to-arrival latency p50 {np.percentile(lat, 50):.2f} ms, "
        f"p99 {np.percentile(lat, 99):.2f} ms, max {lat.max():.2f} ms"
    )
    print(
        f"  baseline (bare PortAudio callback) p50 {np.percentile(base, 50):.2f} ms, "
        f"p99 {np.percentile(base, 99):.2f} ms"
    )
    overhead = np.percentile(lat, 50) - np.percentile(base, 50)
    print(f"  node overhead over baseline: p50 {overhead:+.2f} ms")
    print(f"  CPU share of node + capture worker: {100 * result['cpu_share']:.1f} % of one core")


if __name__ == "__main__":
    main()
