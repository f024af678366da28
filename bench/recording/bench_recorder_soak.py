"""Memory over a long episode: recorder_node records the bench_recorder.py load (2 x 640x480
rgb8 @ 30 fps + audio + joint states @ 200 Hz, ~56 MB/s) for --duration seconds while its
resident memory is sampled. Prints RSS at the start, middle and end, the peak, and the slope of
a least-squares line through the samples after the first minute (what would grow without
bound), with the episode's message counts and drops from its metadata.

    python bench/recording/bench_recorder_soak.py [--duration 600] [--interval 2]
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_recorder import RECORDERS, call, proc_stats, recorder_node, start_load  # noqa: E402

from audio_vla_msgs.srv import StartEpisode, StopEpisode  # noqa: E402

LIMIT_MB = 500
WARM_UP_S = 60.0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=600.0, help="episode length, s")
    p.add_argument("--interval", type=float, default=2.0, help="seconds between RSS samples")
    p.add_argument("--compression", default="zstd")
    p.add_argument("--chunk-size", type=int, default=4 * 2**20, help="recorder chunk_size, bytes")
    p.add_argument("--split-duration", type=float, default=300.0,
                   help="recorder split_duration, s (0: one file)")
    p.add_argument("--out", type=Path, help="keep the bag here (default: a temporary folder)")
    args = p.parse_args()
    env, load = start_load()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        params = [
            f"compression:={args.compression}",
            f"chunk_size:={args.chunk_size}",
            f"split_duration:={args.split_duration}",
            *RECORDERS["recorder_node"],
        ]
        proc = recorder_node(out, params, env)
        try:
            time.sleep(3.0)
            request = StartEpisode.Request(task="soak")
            folder = Path(call(StartEpisode, "/recorder/start_episode", request))
            t0, (cpu0, _, _) = time.monotonic(), proc_stats(proc.pid)
            times, rss = [], []
            next_print = 60.0
            while (now := time.monotonic() - t0) < args.duration:
                _, resident, _ = proc_stats(proc.pid)
                times.append(now)
                rss.append(resident / 2**20)
                if now >= next_print:
                    print(f"  {now / 60:5.1f} min: RSS {rss[-1]:6.1f} MB", flush=True)
                    next_print += 60.0
                time.sleep(args.interval)
            cpu1, _, hwm = proc_stats(proc.pid)
            breakdown = ", ".join(  # heap and stacks / mapped files / DDS shared memory
                " ".join(line.split()[:2]) + " kB"
                for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines()
                if line.startswith(("RssAnon", "RssFile", "RssShmem"))
            )
            elapsed = time.monotonic() - t0
            call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
            time.sleep(2.0)
            _, after_stop, _ = proc_stats(proc.pid)
        finally:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=60)
            for load_proc in load:
                load_proc.send_signal(signal.SIGINT)
            for load_proc in load:
                load_proc.wait(timeout=10)
        meta = yaml.safe_load((folder / "metadata.yaml").read_text())
        info = meta["rosbag2_bagfile_information"]
        size = sum(f.stat().st_size for f in folder.glob("*.mcap"))
        files = len(info["relative_file_paths"])

    t, r = np.asarray(times), np.asarray(rss)

    def slope_after(start_s: float) -> float:
        after = t >= start_s
        return np.polyfit(t[after] / 60, r[after], 1)[0] if after.sum() > 2 else float("nan")

    slope, late_slope = slope_after(min(WARM_UP_S, t[-1] / 2)), slope_after(t[-1] / 2)
    middle = r[np.searchsorted(t, t[-1] / 2)]
    print(f"\nrecorder_node, one {elapsed / 60:.1f} min episode of the bench_recorder.py load:")
    print(
        f"  RSS start {r[0]:.1f} MB, middle {middle:.1f} MB, end {r[-1]:.1f} MB, "
        f"peak {hwm / 2**20:.1f} MB (limit {LIMIT_MB} MB)"
    )
    print(
        f"  slope after the first minute: {slope:+.3f} MB/min "
        f"({slope * 60:+.1f} MB per hour if it went on); over the second half: "
        f"{late_slope:+.3f} MB/min; {after_stop / 2**20:.1f} MB after the stop"
    )
    print(f"  at the end: {breakdown}")
    print(f"  CPU {100 * (cpu1 - cpu0) / elapsed:.1f} % of a core")
    counts = ", ".join(
        f"{t['topic_metadata']['name']} {t['message_count']}"
        for t in info["topics_with_message_count"]
    )
    dropped = (info["custom_data"] or {}).get("audio_vla.dropped_messages", "0")
    print(f"  {info['message_count']} messages ({counts}); dropped by the recorder: {dropped}")
    print(f"  {size / 1e6:.0f} MB on disk in {files} file(s) ({args.compression}, "
          f"{args.chunk_size} B chunks, split every {args.split_duration:g} s)")


if __name__ == "__main__":
    main()
