"""Training-data throughput on 2 cores: the indexed dataset (MCAP chunk index, DataLoader
workers) against a naive loader measured in the same run on the same bags. The naive loader
reads each sample's bag from the start with rosbags' AnyReader, deserialising every message,
until the end of the sample's action chunk, keeping the newest message of each topic.

Bags: full-rate episodes as recorded (two 480x640 rgb8 cameras at 30 fps, 44.1 kHz stereo
audio chunks at 25 Hz, follower and leader joint states at 200 Hz; zstd chunks of 4 MiB).

    python bench/data/bench_dataset.py [--seconds 8] [--episodes 2] [--samples 400]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from torch.utils.data import DataLoader

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "data"))
from episode_bags import (  # noqa: E402
    CHUNK_NS,
    FRAME_NS,
    JOINT_NS,
    MS,
    EpisodeBag,
    Stream,
)

from audio_vla_core.data.dataset import EpisodeDataset, init_worker  # noqa: E402
from audio_vla_core.data.image import image_to_rgb, resize_square  # noqa: E402
from audio_vla_core.data.index import build_index  # noqa: E402
from audio_vla_core.data.spec import DatasetSpec  # noqa: E402
from audio_vla_core.recording import types  # noqa: E402

SHAPE = (480, 640)
_rng = np.random.default_rng(0)
_NOISE = _rng.integers(0, 6, (*SHAPE, 3), dtype=np.uint8)
_Y, _X = np.mgrid[: SHAPE[0], : SHAPE[1]]


def camera_frame(camera: int, i: int, shape: tuple[int, int]) -> np.ndarray:
    """A gradient scene with a moving blob and sensor noise: compresses about like video."""
    blob = ((_X - (40 + 7 * i) % SHAPE[1]) ** 2 + (_Y - 240) ** 2 < 60**2) * 120
    frame = np.stack([(_X // 3 + blob) % 256, (_Y // 2 + 60 * camera) % 256,
                      (_X + _Y) // 5 % 256], axis=-1).astype(np.uint8)
    return frame + _NOISE


def write_bags(root: Path, episodes: int, seconds: float) -> list[Path]:
    frames, chunks, states = int(seconds * 30), int(seconds * 25), int(seconds * 200)
    folders = []
    for e in range(episodes):
        bag = EpisodeBag(
            instruction="pick up the red cup",
            cameras={"third_person": Stream(5 * MS, FRAME_NS, frames, 3 * MS),
                     "wrist": Stream(12 * MS, FRAME_NS, frames, 3 * MS)},
            audio=Stream(0, CHUNK_NS, chunks, CHUNK_NS + MS),
            proprio=Stream(MS, JOINT_NS, states, MS // 2),
            leader=Stream(3 * MS, JOINT_NS, states, MS // 2),
            image_shape=SHAPE, frame=camera_frame)
        folders.append(bag.write(root / f"bench_{e}"))
    return folders


def identity(batch: list) -> list:
    return batch


def measure_dataset(dataset: EpisodeDataset, samples: int, workers: int) -> float:
    order = np.random.default_rng(1).permutation(len(dataset))
    order = np.resize(order, samples + 16).tolist()
    batches = [order[i : i + 8] for i in range(0, len(order), 8)]
    loader = DataLoader(dataset, batch_sampler=batches, collate_fn=identity,
                        num_workers=workers, prefetch_factor=4 if workers else None,
                        worker_init_fn=init_worker)
    it = iter(loader)
    next(it), next(it)  # workers started, caches warm as in a running epoch
    started = time.perf_counter()
    count = sum(len(b) for b in it)
    return count / (time.perf_counter() - started)


def naive_sample(folder: Path, time_ns: int, spec: DatasetSpec) -> dict:
    """Everything up to the sample's chunk end, deserialised, newest message per topic kept."""
    store = types.typestore()
    end = time_ns + spec.chunk_size * spec.step_ns
    newest: dict[str, object] = {}
    leader = []
    with AnyReader([folder], default_typestore=store) as reader:
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            if stamp > end:
                break
            if conn.topic == spec.action_topic:
                leader.append((stamp, msg.position))
            elif stamp <= time_ns:
                newest[conn.topic] = msg
    images = {c: resize_square(image_to_rgb(newest[spec.topic_of(c)]), 224)
              for c in spec.cameras}
    return {"images": images, "audio": newest[spec.audio_topic], "leader": leader}


def measure_naive(dataset: EpisodeDataset, count: int, spec: DatasetSpec) -> float:
    picks = np.random.default_rng(2).integers(0, len(dataset), count)
    started = time.perf_counter()
    for index in picks:
        episode, step = dataset.locate(int(index))
        info = dataset.episodes[episode]
        naive_sample(info.folder, info.step_time(step), spec)
    return count / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="length of each episode")
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--samples", type=int, default=400, help="samples timed per loader")
    parser.add_argument("--naive-samples", type=int, default=6)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity") and len(os.sched_getaffinity(0)) > 2:
        os.sched_setaffinity(0, sorted(os.sched_getaffinity(0))[:2])
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    spec = DatasetSpec()
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        folders = write_bags(Path(tmp), args.episodes, args.seconds)
        size = sum(f.stat().st_size for d in folders for f in d.glob("*.mcap"))
        print(f"wrote {args.episodes} x {args.seconds:.0f} s episodes, {size / 1e6:.0f} MB "
              f"compressed, in {time.perf_counter() - started:.1f} s")
        started = time.perf_counter()
        episodes = [build_index(f, spec) for f in folders]
        scan = time.perf_counter() - started
        print(f"index: {scan / (args.episodes * args.seconds):.3f} s per recorded second "
              f"(one scan; {sum(e.steps for e in episodes)} steps)")
        dataset = EpisodeDataset(episodes, spec)
        first = dataset[len(dataset) // 2]
        bag = dataset.reader(0 if len(episodes) == 1 else 1).bag
        print(f"one sample: {bag.chunks_decoded} of {bag.chunk_count} chunks decoded, "
              f"{bag.bytes_read / 1e6:.1f} MB read; images {first.images['wrist'].shape}")
        dataset.close()
        rows = [("indexed, 2 workers", measure_dataset(dataset, args.samples, 2)),
                ("indexed, in process", measure_dataset(dataset, args.samples // 2, 0)),
                ("naive (AnyReader from the start)",
                 measure_naive(dataset, args.naive_samples, spec))]
    baseline = rows[-1][1]
    print(f"{'loader':<36}{'samples/s':>12}{'x naive':>10}")
    for name, rate in rows:
        print(f"{name:<36}{rate:>12.1f}{rate / baseline:>10.1f}")
    target = rows[0][1] >= 100
    print(f"target >= 100 samples/s on 2 cores: {'met' if target else 'NOT met'}")


if __name__ == "__main__":
    main()
