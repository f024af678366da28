"""Contact-mic capture: capture-to-publish latency, CPU share, and a soak with a lost-frame count.

Starts a JACK dummy server and `contact_mic_node` (with its capture worker), subscribes from
this process and measures, per chunk, the time from the capture of its last frame to its
arrival here. The baseline, measured in the same run on the same server, is a bare PortAudio
callback in this process (no ROS, no worker): the same latency without the node.

Lost frames are counted twice. The node's own count is its `first_frame` jumps. The truth is a
second JACK client (a child process) that writes the server's frame counter into the node's
PortAudio input ports: every frame the server produced and the topic did not carry is a jump
in the received counter, whether or not PortAudio reported it. (The counter client is upstream
of the node's client in the JACK graph, at the node's real-time priority.) A first_frame jump
without a counter jump is time the server itself did not run: the dummy driver, when it wakes
late, restarts its clock instead of catching up, so no frames exist for that time.

`--load N` runs N busy loops; `--rt-load N` runs N SCHED_FIFO processes at `--rt-load-priority`
(default 45, between JACK's default 10 and the Piper driver's 48-50) that spin 6-18 ms and sleep
10-30 ms, like a busy control node. `--realtime-priority` sets the node's parameter (0: the
capture thread stays at JACK's own); the server is started as the tests start it (jackd -P 70
-S -p 441) unless `--jack-priority`, `--jack-async` or `--jack-period` say otherwise.
`--stall-monitor` runs a SCHED_FIFO 90 sleeper on each CPU (1 ms sleeps): nothing outranks it,
so its lateness is time the CPU did not run at all, matched to each loss in the report.

    python bench/sensors/bench_contact_mic.py [--duration 600] [--load 2] [--rt-load 2]
        [--stall-monitor] [--realtime-priority 0] [--jack-priority 10] [--jack-async]

Measured on a 2-core VM shared with other work (60 s with --rt-load 2):
- `--realtime-priority 0 --jack-priority 10 --jack-async` (as before the fixes): 48 JACK cycles
  never published (21,168 frames, 0.8 %), 15 flagged by PortAudio; the node counted 52 gaps.
- `--jack-priority 10 --jack-async`: 1-2 cycles missed; the starved server was late 70 times.
- `--jack-async` (jackd -P 70): 0 frames missing, 0 node gaps.
- 600 s, defaults, `--stall-monitor`: 0 frames missing with or without `--load 2 --rt-load 2`;
  14 and 19 node-reported gaps, all but one (179 frames) within 0.5 s after the VM stopped the
  CPUs (the dummy clock stood still); latency p99 4.8 ms (540 ms under the load). With
  `--jack-async`: 16 cycles missing, each at such a stall. Details: docs/ARCHITECTURE.md,
  contact microphones.

The baseline is ~0 by construction on JACK (PortAudio's times there are the cycle's start).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from support.jack import PERIOD, PRIORITY, SAMPLE_RATE, JackServer  # noqa: E402
from support.processes import wait_for  # noqa: E402

SR, BLOCK = SAMPLE_RATE, 1764
COUNTER_BITS = 22  # per channel: exact in float32 as k / 2**22
COUNTER_MOD = 1 << COUNTER_BITS


def jackd_xruns(log: Path) -> dict[str, int]:
    text = log.read_text(errors="replace")
    return {
        "server late": text.count("JackTimedDriver::Process XRun"),
        "client late": text.count("was not finished"),
    }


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


def other_realtime_threads(exclude: set[int]) -> set[str]:
    """SCHED_FIFO/RR threads of other processes that used CPU (ps's lifetime share >= 1 %)."""
    out = subprocess.run(
        ["ps", "-eLo", "pid=,cls=,rtprio=,pcpu=,comm="], capture_output=True, text=True
    ).stdout
    seen = set()
    for line in out.splitlines():
        pid, cls, prio, pcpu, comm = line.split(None, 4)
        if cls in ("FF", "RR") and int(pid) not in exclude and float(pcpu) >= 1.0:
            seen.add(f"{comm.strip()} {cls} {prio}")
    return seen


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


def frame_counter_child(priority: int) -> None:
    """A JACK client writing the server's frame counter (low and high 22 bits, as k / 2**22)
    into the first two PortAudio input ports, until SIGTERM."""
    import gc

    import jack

    from piper_driver.realtime import use_realtime_priority

    gc.disable()
    client = jack.Client("frame_counter", no_start_server=True)
    outs = [client.outports.register(f"out_{i}") for i in range(2)]
    first = [True]

    def process(frames: int) -> None:
        if first[0]:
            first[0] = False
            use_realtime_priority(priority, "frame counter")
        f = client.last_frame_time + np.arange(frames, dtype=np.int64)
        outs[0].get_array()[:] = (f % COUNTER_MOD) / COUNTER_MOD
        outs[1].get_array()[:] = ((f >> COUNTER_BITS) % COUNTER_MOD) / COUNTER_MOD

    client.set_process_callback(process)
    client.activate()
    while len(ins := client.get_ports("PortAudio:", is_audio=True, is_input=True)) < 2:
        time.sleep(0.05)
    for out, inp in zip(outs, ins, strict=False):
        client.connect(out, inp)
    print("connected", flush=True)
    signal.sigwait({signal.SIGTERM, signal.SIGINT})
    client.deactivate()
    client.close()


class CounterCheck:
    """Follows the frame counter through the received chunks."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.last: int | None = None
        self.missing = 0  # frames the server produced that no chunk carried
        self.jumps = 0
        self.repeats = 0  # the counter client itself late: it left its previous buffer
        self.events: list[tuple[float, int]] = []  # (arrival time, frames missing)

    def add(self, audio: np.ndarray) -> None:
        counter = np.rint(audio[:, 0].astype(np.float64) * COUNTER_MOD).astype(np.int64)
        counter += np.rint(audio[:, 1].astype(np.float64) * COUNTER_MOD).astype(np.int64) << 22
        if self.last is None:
            if counter.min() <= 0:
                return  # not connected yet
            steps = np.diff(counter)
        else:
            steps = np.diff(counter, prepend=self.last)
        self.last = int(counter[-1])
        ahead = steps[steps > 1]
        if len(ahead):
            self.events.append((time.time(), int(np.sum(ahead - 1))))
        self.missing += int(np.sum(ahead - 1))
        self.jumps += len(ahead)
        self.repeats += int(np.sum(steps < 1))


def measure_node(seconds: float, realtime_priority: int | None, exclude: set[int]) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node

    from audio_vla_core.ros import qos
    from audio_vla_core.ros.conversions import msg_to_audio
    from audio_vla_msgs.msg import AudioChunk

    rclpy.init()
    node = Node("bench_contact_mic")
    latencies: list[float] = []
    firsts: list[int] = []
    gap_events: list[tuple[float, int]] = []
    counter = CounterCheck()
    arrived = [0]
    measuring = threading.Event()
    diag: dict[str, str] = {}

    def on_chunk(msg):
        now = time.time_ns()
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        arrived[0] += 1
        if counter.last is None or measuring.is_set():
            counter.add(msg_to_audio(msg))
        if measuring.is_set():
            latencies.append((now - stamp - msg.frames * 10**9 // SR) / 1e6)
            if firsts and msg.first_frame != firsts[-1] + BLOCK:
                gap_events.append((now / 1e9, msg.first_frame - firsts[-1] - BLOCK))
            firsts.append(msg.first_frame)

    def on_diagnostics(array):
        for status in array.status:
            if status.name.startswith("contact_mic"):
                diag.update({kv.key: kv.value for kv in status.values})

    node.create_subscription(AudioChunk, "/contact_mic/audio", on_chunk, qos.AUDIO)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, qos.DIAGNOSTICS)
    stop = threading.Event()
    spinner = threading.Thread(
        target=lambda: [rclpy.spin_once(node, timeout_sec=0.1) for _ in iter(stop.is_set, True)]
    )
    spinner.start()
    exe = str(Path(sys.executable).parent / "contact_mic_node")
    params = ["-p", "device:=system"]
    if realtime_priority is not None:
        params += ["-p", f"realtime_priority:={realtime_priority}"]
    proc = subprocess.Popen(
        [exe, "--ros-args", *params], stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT
    )
    counter_proc = None
    try:
        wait_for(lambda: arrived[0] > 0, 20, "first audio chunk")
        counter_proc = subprocess.Popen(
            [sys.executable, __file__, "--frame-counter-child", str(realtime_priority or 60)],
            stdout=subprocess.PIPE,
            text=True,
        )
        wait_for(lambda: counter.last is not None, 20, "the frame counter in the chunks")
        time.sleep(1.0)
        counter.reset()  # count from the next chunk on
        measuring.set()
        started = time.time()
        pids = [proc.pid, *children(proc.pid)]
        cpu0, t0 = cpu_seconds(pids), time.monotonic()
        rt_threads: set[str] = set()
        deadline = t0 + seconds
        while time.monotonic() < deadline:
            time.sleep(min(10.0, deadline - time.monotonic()))
            rt_threads |= other_realtime_threads({*pids, counter_proc.pid, *exclude})
            print(
                f"  {time.monotonic() - t0:6.0f} s: {len(latencies)} chunks, "
                f"{counter.missing} frames missing, load {os.getloadavg()[0]:.1f}",
                flush=True,
            )
        cpu = cpu_seconds(pids) - cpu0
        elapsed = time.monotonic() - t0
        measuring.clear()
        snapshot = dict(diag)
    finally:
        for p in (counter_proc, proc):
            if p is not None and p.poll() is None:
                p.terminate()
                p.wait(timeout=10)
        stop.set()
        spinner.join()
        node.destroy_node()
        rclpy.shutdown()
    jumps = np.diff(firsts)
    return {
        "latency": np.array(latencies),
        "chunks": len(firsts),
        "expected": elapsed * SR / BLOCK,
        "lost_frames": int(np.sum(jumps[jumps != BLOCK] - BLOCK)),
        "gaps": int(np.sum(jumps != BLOCK)),
        "counter": counter,
        "cpu_share": cpu / elapsed,
        "diagnostics": snapshot,
        "rt_threads": sorted(rt_threads),
        "gap_events": gap_events,
        "started": started,
    }


def stall_monitor_child(cpu: int) -> None:
    """cyclictest-like: SCHED_FIFO 90 on one CPU, 1 ms sleeps; prints each wakeup more than
    5 ms late (time, ms). Nothing in the system outranks it, so its lateness is time the whole
    CPU was not running: the hypervisor, or the kernel with interrupts off."""
    import gc

    os.sched_setaffinity(0, {cpu})
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(90))
    gc.disable()
    due = time.monotonic()
    while True:
        due += 0.001
        if (wait := due - time.monotonic()) > 0:
            time.sleep(wait)
        late = time.monotonic() - due
        if late > 0.005:
            print(f"{time.time():.3f} {late * 1e3:.1f}", flush=True)
        if late > 0.001:
            due = time.monotonic()


def start_stall_monitors() -> list[subprocess.Popen]:
    return [
        subprocess.Popen(
            [sys.executable, __file__, "--stall-monitor-child", str(cpu)],
            stdout=subprocess.PIPE,
            text=True,
        )
        for cpu in sorted(os.sched_getaffinity(0))
    ]


def collect_stalls(monitors: list[subprocess.Popen]) -> list[tuple[float, int, float]]:
    stalls = []
    for cpu, proc in enumerate(monitors):
        proc.terminate()
        out, _ = proc.communicate(timeout=10)
        for line in out.splitlines():
            t, ms = line.split()
            stalls.append((float(t), cpu, float(ms)))
    return sorted(stalls)


def describe_events(events, stalls, since: float) -> list[str]:
    """Each loss with the CPU stalls within 0.5 s before it (when the chunk after it arrived)."""
    lines = []
    for t, frames in events[:20]:
        near = [f"cpu{c} {ms:.0f} ms" for ts, c, ms in stalls if t - 0.5 <= ts <= t + 0.05]
        lines.append(
            f"    t={t - since:6.1f} s: {frames:5d} frames; CPU stalls: {', '.join(near) or 'none'}"
        )
    return lines


def rt_spinner(priority: int) -> None:
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    while True:
        end = time.perf_counter() + random.uniform(0.006, 0.018)
        while time.perf_counter() < end:
            pass
        time.sleep(random.uniform(0.010, 0.030))


def start_load(busy: int, rt: int, rt_priority: int) -> list[subprocess.Popen]:
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    procs += [
        subprocess.Popen([sys.executable, __file__, "--rt-spinner-child", str(rt_priority)])
        for _ in range(rt)
    ]
    return procs


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=60.0, help="soak length in s (600 = 10 min)")
    p.add_argument("--load", type=int, default=0, help="busy-loop processes beside the node")
    p.add_argument("--rt-load", type=int, default=0, help="SCHED_FIFO spinner processes")
    p.add_argument("--rt-load-priority", type=int, default=45)
    p.add_argument(
        "--realtime-priority", type=int, help="the node's parameter (default: its default)"
    )
    p.add_argument(
        "--jack-priority", type=int, default=PRIORITY, help="jackd -P (its own default: 10)"
    )
    p.add_argument("--jack-period", type=int, default=PERIOD, help="jackd dummy -p (frames)")
    p.add_argument("--jack-async", action="store_true", help="jackd without -S (its default mode)")
    p.add_argument(
        "--stall-monitor",
        action="store_true",
        help="log CPU stalls (a SCHED_FIFO 90 sleeper per CPU) and match them to the losses",
    )
    p.add_argument("--baseline-child", type=float, help=argparse.SUPPRESS)
    p.add_argument("--stall-monitor-child", type=int, help=argparse.SUPPRESS)
    p.add_argument("--frame-counter-child", type=int, help=argparse.SUPPRESS)
    p.add_argument("--rt-spinner-child", type=int, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.baseline_child:
        print(json.dumps(baseline_child(args.baseline_child)))
        return
    if args.frame_counter_child is not None:
        frame_counter_child(args.frame_counter_child)
        return
    if args.rt_spinner_child is not None:
        rt_spinner(args.rt_spinner_child)
        return
    if args.stall_monitor_child is not None:
        stall_monitor_child(args.stall_monitor_child)
        return
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    log = Path(tempfile.mkdtemp(prefix="bench_contact_mic_")) / "jackd.log"
    server = JackServer(
        f"audiovla_bench{os.getpid()}",
        priority=args.jack_priority,
        period=args.jack_period,
        sync=not args.jack_async,
        log_path=log,
    )
    server.start()
    os.environ.update(JACK_DEFAULT_SERVER=server.name, JACK_NO_START_SERVER="1")
    load = start_load(args.load, args.rt_load, args.rt_load_priority)
    monitors = start_stall_monitors() if args.stall_monitor else []
    stalls: list[tuple[float, int, float]] = []
    try:
        base = baseline(10.0)
        result = measure_node(
            args.duration, args.realtime_priority, {p.pid for p in (*load, *monitors)}
        )
        xruns = jackd_xruns(log)
    finally:
        for proc in load:
            proc.kill()
            proc.wait()
        if monitors:
            stalls = collect_stalls(monitors)
        server.stop()
    lat, counter, diag = result["latency"], result["counter"], result["diagnostics"]
    jackd = f"-P {args.jack_priority}{'' if args.jack_async else ' -S'} -p {args.jack_period}"
    print(
        f"\ncontact_mic_node, {args.duration:g} s at 44.1 kHz, 1764-frame chunks (JACK dummy, "
        f"jackd {jackd}); load {args.load} busy + {args.rt_load} SCHED_FIFO "
        f"{args.rt_load_priority} spinners"
    )
    print(
        f"  capture thread {diag.get('capture_thread', '?')}; other real-time threads seen: "
        f"{', '.join(result['rt_threads']) or 'none'}"
    )
    print(
        f"  chunks {result['chunks']} (expected {result['expected']:.0f}); node-reported gaps "
        f"{result['gaps']}, lost frames {result['lost_frames']} (PortAudio overflow flags "
        f"{diag.get('overflows', '?')}, gaps found by the clock {diag.get('gaps_unflagged', '?')})"
    )
    print(
        f"  frame counter: {counter.missing} frames the server produced were never published "
        f"({counter.jumps} jumps); counter client late {counter.repeats} times; "
        f"jackd: server late {xruns['server late']}, a client late {xruns['client late']}"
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
    since = result["started"]
    if counter.events:
        print("  frames missing (frame counter), first 20:")
        print("\n".join(describe_events(counter.events, stalls, since)))
    if result["gap_events"]:
        print("  node-reported gaps, first 20:")
        print("\n".join(describe_events(result["gap_events"], stalls, since)))
    if args.stall_monitor:
        measured = [s for s in stalls if since <= s[0]]
        worst = max((ms for *_, ms in measured), default=0.0)
        print(
            f"  CPU stalls (SCHED_FIFO 90 sleeper late): {sum(ms > 10 for *_, ms in measured)} "
            f"over 10 ms, {sum(ms > 40 for *_, ms in measured)} over 40 ms, worst {worst:.0f} ms"
        )
    print(f"  CPU share of node + capture worker: {100 * result['cpu_share']:.1f} % of one core")


if __name__ == "__main__":
    main()
