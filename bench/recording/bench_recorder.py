"""Live recording load: two 640x480 rgb8 streams at 30 fps + audio + joint states at 200 Hz
(about 56 MB/s) published by other processes. recorder_node (receiver thread; with chunk
CRCs; with `receive_thread: false`, one executor callback per message) against a naive recorder
(deserialising subscriptions + rosbags' Writer), all measured in the same run on the same load:
CPU share, messages lost per topic, peak memory. With --rounds N the recorders take turns N
times and the medians are compared, so a change in the machine's load hits each of them.

    python bench/recording/bench_recorder.py [--seconds 20] [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from rosbags.highlevel import AnyReader

from audio_vla_msgs.srv import StartEpisode, StopEpisode

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent
IMAGES = ("/cameras/third_person/image_raw", "/cameras/wrist/image_raw")
AUDIO = "/contact_mic/audio"
JOINTS = "/piper/joint_states"
TOPICS = (*IMAGES, AUDIO, JOINTS)
RECORDERS = {  # name -> recorder_node parameters (None: the naive recorder)
    "recorder_node": ["receive_thread:=true"],
    "recorder_node (no chunk CRCs)": ["receive_thread:=true", "chunk_crc:=false"],
    "recorder_node (executor)": ["receive_thread:=false"],
    "naive": None,
}


def proc_stats(pid: int) -> tuple[float, int, int]:
    """CPU seconds, resident and peak resident memory (bytes) of a process."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    cpu = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    status = {
        line.split(":")[0]: int(line.split()[1]) * 1024
        for line in Path(f"/proc/{pid}/status").read_text().splitlines()
        if line.startswith(("VmRSS", "VmHWM"))
    }
    return cpu, status["VmRSS"], status["VmHWM"]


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


def start_load() -> tuple[dict, list[subprocess.Popen]]:
    """A private ROS domain for this bench, rclpy up, and the load publishers started."""
    os.environ.update(
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(150 + os.getpid() % 50)
    )
    env = dict(os.environ)
    import rclpy

    rclpy.init()
    return env, load_processes(env)


def load_processes(env: dict) -> list[subprocess.Popen]:
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    cameras = (("cam_tp", "/cameras/third_person", AUDIO), ("cam_wr", "/cameras/wrist", "/unused"))
    return [
        *(
            subprocess.Popen(
                [
                    str(BIN / "signal_generator_node"),
                    "--ros-args",
                    "-r",
                    f"__node:={node}",
                    "-r",
                    f"__ns:={namespace}",
                    "-r",
                    f"audio:={audio}",
                ],
                **quiet,
            )
            for node, namespace, audio in cameras
        ),
        subprocess.Popen([sys.executable, str(HERE / "joint_publisher.py")], **quiet),
    ]


def recorder_node(out: Path, params: list[str], env: dict) -> subprocess.Popen:
    topics = f"topics:=[{', '.join(TOPICS)}]"
    args = [f"output_dir:={out}", topics, *params]
    return subprocess.Popen(
        [str(BIN / "recorder_node"), "--ros-args", *(x for a in args for x in ("-p", a))],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )


def losses(folder: Path) -> tuple[dict[str, int], dict[str, int]]:
    """Per topic: messages in the bag, and messages missing between the first and the last
    (camera frame counters, audio first_frame, the joint publisher's counter)."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from audio_vla_core.recording import types
    from audio_vla_core.signals import COUNTER_PIXELS

    sequence: dict[str, list[int]] = {t: [] for t in TOPICS}
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        conns = [c for c in reader.connections if c.topic in TOPICS]
        for conn, _, raw in reader.messages(connections=conns):
            if conn.topic == JOINTS:  # (rclpy's CDR carries padding rosbags refuses here)
                msg = deserialize_message(raw, JointState)
                sequence[conn.topic].append(round(msg.position[0] * 1e3))
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic in IMAGES:
                pixels = bytes(msg.data[0 : 3 * COUNTER_PIXELS : 3])
                sequence[conn.topic].append(int.from_bytes(pixels, "big"))
            else:
                sequence[conn.topic].append(msg.first_frame // msg.frames)
    counts = {t: len(s) for t, s in sequence.items()}
    lost = {t: s[-1] - s[0] + 1 - len(s) if s else -1 for t, s in sequence.items()}
    return counts, lost


def run_recorder(kind: str, seconds: float, out: Path, env: dict, compression: str) -> dict:
    params = RECORDERS[kind]
    if params is not None:
        proc = recorder_node(out, [f"compression:={compression}", *params], env)
        time.sleep(3.0)  # discovery and subscriptions
        request = StartEpisode.Request(task="bench")
        folder = Path(call(StartEpisode, "/recorder/start_episode", request))
        cpu0, _, _ = proc_stats(proc.pid)
        time.sleep(seconds)
        cpu1, rss, hwm = proc_stats(proc.pid)
        call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
        custom = yaml.safe_load((folder / "metadata.yaml").read_text())[
            "rosbag2_bagfile_information"
        ]["custom_data"]
        dropped = int(custom.get("audio_vla.dropped_messages", 0))
    else:
        folder = out / "naive"
        proc = subprocess.Popen(
            [sys.executable, str(HERE / "naive_recorder.py"), str(folder)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        time.sleep(3.0)
        cpu0, _, _ = proc_stats(proc.pid)
        time.sleep(seconds)
        cpu1, rss, hwm = proc_stats(proc.pid)
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
        dropped = 0
    counts, lost = losses(folder)
    size = sum(p.stat().st_size for p in folder.glob("*.mcap"))
    return {
        "cpu": (cpu1 - cpu0) / seconds,
        "rss_mb": rss / 2**20,
        "hwm_mb": hwm / 2**20,
        "counts": counts,
        "lost": lost,
        "dropped": dropped,
        "mb": size / 1e6,
    }


def short(topic: str) -> str:
    return {AUDIO: "audio", JOINTS: "joints"}.get(topic, topic.split("/")[2])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=20.0, help="recorded per recorder and round")
    p.add_argument("--rounds", type=int, default=1, help="turns each recorder takes")
    p.add_argument("--compression", default="zstd", help="recorder_node's: zstd, lz4 or none")
    p.add_argument("--recorders", nargs="+", choices=list(RECORDERS), default=list(RECORDERS))
    args = p.parse_args()
    env, load = start_load()
    results: dict[str, list[dict]] = {kind: [] for kind in args.recorders}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for round_ in range(args.rounds):
                for kind in args.recorders:
                    out = Path(tmp) / f"{len(results[kind])}-{kind.replace(' ', '_')}"
                    r = run_recorder(kind, args.seconds, out, env, args.compression)
                    results[kind].append(r)
                    print(f"round {round_ + 1} {kind}: CPU {100 * r['cpu']:.1f} %", flush=True)
                    for bag in out.rglob("*.mcap"):
                        bag.unlink()  # keep the disk free for the next turn
    finally:
        for proc in load:
            proc.send_signal(signal.SIGINT)
        for proc in load:
            proc.wait(timeout=10)
    print(
        f"\nrecording {args.seconds:g} s x {args.rounds} round(s) of 2 x 640x480 rgb8 @ 30 fps "
        f"+ audio @ 25 Hz + joints @ 200 Hz (recorder_node compression: {args.compression})"
    )
    cpu = {kind: statistics.median(r["cpu"] for r in runs) for kind, runs in results.items()}
    for kind, runs in results.items():
        lost = ", ".join(
            f"{short(t)} {sum(r['lost'][t] for r in runs)}/{sum(r['counts'][t] for r in runs)}"
            for t in TOPICS
        )
        rounds = ", ".join(f"{100 * r['cpu']:.1f}" for r in runs)
        rss, hwm = max(r["rss_mb"] for r in runs), max(r["hwm_mb"] for r in runs)
        print(
            f"  {kind:27s} CPU {100 * cpu[kind]:5.1f} % of a core (rounds: {rounds}), "
            f"RSS {rss:4.0f} MB (peak {hwm:.0f}), "
            f"{statistics.median(r['mb'] for r in runs):.0f} MB on disk\n"
            f"  {'':27s} lost/recorded: {lost}; dropped by the recorder: "
            f"{sum(r['dropped'] for r in runs)}"
        )
    if "naive" in cpu:
        for kind in cpu:
            if kind != "naive":
                print(f"  {kind} / naive CPU: {cpu[kind] / cpu['naive']:.2f}")


if __name__ == "__main__":
    main()
