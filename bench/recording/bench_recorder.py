"""Live recording load: two 640x480 rgb8 streams at 30 fps + audio + joint states at 200 Hz
(about 56 MB/s) published by other processes. recorder_node against a naive recorder
(deserialising subscriptions + rosbags' Writer), measured in the same run on the same load:
frames lost, CPU share and peak memory of each recorder.

    python bench/recording/bench_recorder.py [--seconds 20]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rosbags.highlevel import AnyReader

from audio_vla_msgs.srv import StartEpisode, StopEpisode

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent
IMAGES = ("/cameras/third_person/image_raw", "/cameras/wrist/image_raw")


def proc_stats(pid: int) -> tuple[float, int]:
    """CPU seconds and peak resident memory (bytes) of a process."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    cpu = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    hwm = next(
        int(line.split()[1]) * 1024
        for line in Path(f"/proc/{pid}/status").read_text().splitlines()
        if line.startswith("VmHWM")
    )
    return cpu, hwm


def call(srv_type: type, name: str, request) -> str:
    import rclpy
    from rclpy.node import Node

    node = Node("bench_client")
    client = node.create_client(srv_type, name)
    client.wait_for_service(timeout_sec=10)
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=120)
    node.destroy_node()
    return future.result().message


def load_processes(env: dict) -> list[subprocess.Popen]:
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return [
        subprocess.Popen(
            [
                str(BIN / "signal_generator_node"),
                "--ros-args",
                "-r",
                "__node:=cam_tp",
                "-r",
                "__ns:=/cameras/third_person",
                "-r",
                "audio:=/contact_mic/audio",
            ],
            **quiet,
        ),
        subprocess.Popen(
            [
                str(BIN / "signal_generator_node"),
                "--ros-args",
                "-r",
                "__node:=cam_wr",
                "-r",
                "__ns:=/cameras/wrist",
                "-r",
                "audio:=/unused/audio",
            ],
            **quiet,
        ),
        subprocess.Popen([sys.executable, str(HERE / "joint_publisher.py")], **quiet),
    ]


def frames_lost(folder: Path) -> tuple[dict[str, int], float]:
    from audio_vla_core.recording import types

    counters: dict[str, list[int]] = {t: [] for t in IMAGES}
    total = 0
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        conns = [c for c in reader.connections if c.topic in IMAGES]
        for conn, _, raw in reader.messages(connections=conns):
            data = reader.deserialize(raw, conn.msgtype).data
            counters[conn.topic].append(int.from_bytes(bytes(data[0:12:3]), "big"))
        total = sum(c.msgcount for c in reader.connections)
    lost = {t: int(c[-1] - c[0] + 1 - len(c)) if c else -1 for t, c in counters.items()}
    return lost, total


def run_recorder(kind: str, seconds: float, out: Path, env: dict, compression: str) -> dict:
    if kind == "recorder_node":
        proc = subprocess.Popen(
            [
                str(BIN / "recorder_node"),
                "--ros-args",
                "-p",
                f"output_dir:={out}",
                "-p",
                f"compression:={compression}",
                "-p",
                "topics:=[/cameras/third_person/image_raw, /cameras/wrist/image_raw, "
                "/contact_mic/audio, /piper/joint_states]",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        time.sleep(3.0)  # discovery and subscriptions
        folder = Path(
            call(StartEpisode, "/recorder/start_episode", StartEpisode.Request(task="bench"))
        )
        cpu0, _ = proc_stats(proc.pid)
        time.sleep(seconds)
        cpu1, hwm = proc_stats(proc.pid)
        call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    else:
        folder = out / "naive"
        proc = subprocess.Popen(
            [sys.executable, str(HERE / "naive_recorder.py"), str(folder)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        time.sleep(3.0)
        cpu0, _ = proc_stats(proc.pid)
        time.sleep(seconds)
        cpu1, hwm = proc_stats(proc.pid)
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    lost, total = frames_lost(folder)
    size = sum(p.stat().st_size for p in folder.glob("*.mcap"))
    return {
        "cpu": (cpu1 - cpu0) / seconds,
        "rss_mb": hwm / 2**20,
        "lost": lost,
        "messages": total,
        "mb": size / 1e6,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=20.0)
    p.add_argument("--compression", default="zstd", help="recorder_node's: zstd, lz4 or none")
    args = p.parse_args()
    os.environ.update(
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(150 + os.getpid() % 50)
    )
    env = dict(os.environ)
    import rclpy

    rclpy.init()
    load = load_processes(env)
    results = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for kind in ("recorder_node", "naive"):
                results[kind] = run_recorder(
                    kind, args.seconds, Path(tmp) / kind, env, args.compression
                )
    finally:
        for proc in load:
            proc.send_signal(signal.SIGINT)
        for proc in load:
            proc.wait(timeout=10)
    print(f"\nrecording {args.seconds:g} s of 2 x 640x480 rgb8 @ 30 fps + audio + joints @ 200 Hz")
    print(f"(recorder_node compression: {args.compression})")
    for kind, r in results.items():
        lost = ", ".join(f"{t.split('/')[2]} {n}" for t, n in r["lost"].items())
        print(
            f"  {kind:14s} CPU {100 * r['cpu']:5.1f} % of a core, peak RSS {r['rss_mb']:6.0f} MB, "
            f"frames lost: {lost}, {r['messages']} messages, {r['mb']:.0f} MB on disk"
        )
    ratio = results["recorder_node"]["cpu"] / results["naive"]["cpu"]
    print(f"  recorder_node / naive CPU: {ratio:.2f}")


if __name__ == "__main__":
    main()
