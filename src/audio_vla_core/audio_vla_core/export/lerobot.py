"""``audio-vla export lerobot``: indexed episode bags -> a LeRobot v3.0 dataset folder.

Each 25 Hz step of the training dataset becomes one frame: the cameras' full-resolution
frames newest at or before the step (mp4), the follower joints as ``observation.state``, the
leader joints as ``action``, the step's audio window as ``observation.audio`` (float32
[channels, samples]), and the instruction as the task. Frames are read in order, so each bag
chunk is decompressed about once.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from audio_vla_core.data.errors import DatasetError
from audio_vla_core.data.index import EpisodeIndex
from audio_vla_core.data.reader import EpisodeReader
from audio_vla_core.data.spec import DatasetSpec
from audio_vla_core.data.stats import FeatureStats
from audio_vla_core.export import lerobot_layout as layout
from audio_vla_core.export.moments import ChannelMoments
from audio_vla_core.export.video import Mp4Writer

IMAGE_STRIDE = 4  # pixels sampled for image statistics: every 4th row and column


@dataclass(frozen=True)
class ExportSummary:
    out: Path
    episodes: int
    frames: int
    tasks: int
    data_files: int
    video_files: int


class _Videos:
    """One mp4 per camera at a time, rolled over to the next file at the size limit."""

    def __init__(self, out: Path, fps: int) -> None:
        self.out = out
        self.fps = fps
        self.writers: dict[str, Mp4Writer] = {}
        self.position: dict[str, tuple[int, int]] = {}
        self.files = 0

    def writer(self, camera: str, frame: np.ndarray) -> Mp4Writer:
        writer = self.writers.get(camera)
        if writer is None:
            chunk, file = self.position.setdefault(camera, (0, 0))
            path = self.out / layout.VIDEO_PATH.format(video_key=layout.video_key(camera),
                                                       chunk_index=chunk, file_index=file)
            writer = self.writers[camera] = Mp4Writer(path, self.fps, *frame.shape[:2])
            self.files += 1
        return writer

    def roll_full(self) -> None:
        for camera, writer in list(self.writers.items()):
            if writer.size_mb() >= layout.VIDEO_FILE_MB:
                writer.close()
                del self.writers[camera]
                self.position[camera] = layout.next_file(*self.position[camera])

    def close(self) -> None:
        for writer in self.writers.values():
            writer.close()


class _DataFiles:
    """Episode tables appended to ``data/chunk-XXX/file-YYY.parquet``, rolled at the limit."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.position = (0, 0)
        self.files = 0
        self._writer: pq.ParquetWriter | None = None
        self._mb = 0.0

    def write(self, table: pa.Table) -> tuple[int, int]:
        """Append one episode; returns the (chunk, file) it went to."""
        if self._writer is not None and self._mb >= layout.DATA_FILE_MB:
            self._writer.close()
            self._writer, self._mb = None, 0.0
            self.position = layout.next_file(*self.position)
        if self._writer is None:
            chunk, file = self.position
            path = self.out / layout.DATA_PATH.format(chunk_index=chunk, file_index=file)
            path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = pq.ParquetWriter(path, table.schema)
            self.files += 1
        self._writer.write_table(table)
        self._mb += table.nbytes / 2**20
        return self.position

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


def _vectors(rows: np.ndarray) -> pa.Array:
    """``[N, D]`` -> a fixed-length list column (LeRobot's 1-D feature)."""
    return pa.FixedSizeListArray.from_arrays(pa.array(rows.ravel(), pa.float32()), rows.shape[1])


def _nested(rows: np.ndarray) -> pa.Array:
    """``[N, C, S]`` -> a list of lists column (LeRobot's 2-D feature)."""
    n, c, s = rows.shape
    inner = pa.ListArray.from_arrays(np.arange(0, n * c * s + 1, s, dtype=np.int32),
                                     pa.array(rows.ravel(), pa.float32()))
    return pa.ListArray.from_arrays(np.arange(0, n * c + 1, c, dtype=np.int32), inner)


def _episode_stats(episode: EpisodeIndex) -> dict[str, Any]:
    """``stats/<feature>/<stat>`` columns of the episodes table (exact, per episode)."""
    columns: dict[str, Any] = {}
    for key, rows in ((layout.STATE, episode.proprio), (layout.ACTION, episode.actions)):
        s = FeatureStats.of(rows)
        for name, value in (("min", s.min), ("max", s.max), ("mean", s.mean), ("std", s.std),
                            ("count", [s.count])):
            columns[f"stats/{key}/{name}"] = np.asarray(value).tolist()
    return columns


def _vector_stats(rows: np.ndarray) -> dict[str, list]:
    s = FeatureStats.of(rows)
    out = {"min": s.min, "max": s.max, "mean": s.mean, "std": s.std, "count": [s.count],
           **s.quantiles}
    return {k: np.asarray(v).tolist() for k, v in out.items()}


class LeRobotExport:
    """Writes the dataset in one pass over the episodes; :meth:`run` returns the summary."""

    def __init__(self, episodes: Sequence[EpisodeIndex], out: Path, spec: DatasetSpec,
                 robot_type: str = "agilex_piper") -> None:
        if out.exists() and any(out.iterdir()):
            raise DatasetError(f"{out} exists and is not empty; choose a new folder")
        if not episodes:
            raise DatasetError("no episodes to export")
        self.episodes = list(episodes)
        self.out = out
        self.spec = spec
        self.robot_type = robot_type
        self.tasks: dict[str, int] = {}
        for e in self.episodes:
            self.tasks.setdefault(e.instruction, len(self.tasks))
        self.shapes: dict[str, tuple[int, int]] = {}
        self.images = {c: ChannelMoments(3, (3, 1, 1)) for c in spec.cameras}
        self.audio = ChannelMoments(spec.audio_channels, (spec.audio_channels, 1))

    def run(self, progress: Callable[[int], None] = lambda frames: None) -> ExportSummary:
        videos, data = _Videos(self.out, self.spec.fps), _DataFiles(self.out)
        rows: list[dict[str, Any]] = []
        frames = 0
        try:
            for number, episode in enumerate(self.episodes):
                rows.append(self._episode(number, episode, frames, videos, data, progress))
                frames += episode.steps
        finally:
            videos.close()
            data.close()
        self._write_meta(rows, frames)
        return ExportSummary(self.out, len(self.episodes), frames, len(self.tasks), data.files,
                             videos.files)

    def _episode(self, number: int, episode: EpisodeIndex, first: int, videos: _Videos,
                 data: _DataFiles, progress: Callable[[int], None]) -> dict[str, Any]:
        spec, n = self.spec, episode.steps
        reader = EpisodeReader(episode, spec)
        starts = {}
        audio = np.empty((n, spec.audio_channels, spec.audio_samples), np.float32)
        try:
            for step in range(n):
                for camera in spec.cameras:
                    frame = reader.image(camera, step)
                    writer = videos.writer(camera, frame)
                    starts.setdefault(camera, writer.frames)
                    writer.write(frame)
                    self.shapes.setdefault(camera, frame.shape[:2])
                    sampled = frame[::IMAGE_STRIDE, ::IMAGE_STRIDE].reshape(-1, 3)
                    self.images[camera].add(sampled / 255.0)
                audio[step] = reader.audio(step)[0]
                self.audio.add(audio[step].T)
                progress(1)
        finally:
            reader.close()
        steps = np.arange(n, dtype=np.int64)
        table = pa.table({
            layout.STATE: _vectors(episode.proprio),
            layout.ACTION: _vectors(episode.actions),
            layout.AUDIO: _nested(audio),
            "timestamp": pa.array((steps / spec.fps).astype(np.float32)),
            "frame_index": pa.array(steps),
            "episode_index": pa.array(np.full(n, number, np.int64)),
            "index": pa.array(first + steps),
            "task_index": pa.array(np.full(n, self.tasks[episode.instruction], np.int64)),
        })
        chunk, file = data.write(table)
        row: dict[str, Any] = {
            "episode_index": number, "tasks": [episode.instruction], "length": n,
            "data/chunk_index": chunk, "data/file_index": file,
            "dataset_from_index": first, "dataset_to_index": first + n,
        }
        for camera in spec.cameras:
            key = f"videos/{layout.video_key(camera)}"
            chunk, file = videos.position[camera]
            row[f"{key}/chunk_index"], row[f"{key}/file_index"] = chunk, file
            row[f"{key}/from_timestamp"] = starts[camera] / spec.fps
            row[f"{key}/to_timestamp"] = (starts[camera] + n) / spec.fps
        row["meta/episodes/chunk_index"], row["meta/episodes/file_index"] = 0, 0
        row.update(_episode_stats(episode))
        videos.roll_full()
        return row

    def _write_meta(self, rows: list[dict[str, Any]], frames: int) -> None:
        episodes_path = self.out / layout.EPISODES_PATH.format(chunk_index=0, file_index=0)
        episodes_path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.Table.from_pylist(rows), episodes_path)
        tasks = pd.DataFrame({"task_index": list(self.tasks.values())},
                             index=pd.Index(list(self.tasks), name="task"))
        tasks.to_parquet(self.out / layout.TASKS_PATH)
        info = layout.info(self.spec, self.shapes, episodes=len(self.episodes), frames=frames,
                           tasks=len(self.tasks), robot_type=self.robot_type)
        (self.out / layout.INFO_PATH).write_text(json.dumps(info, indent=4) + "\n")
        (self.out / layout.STATS_PATH).write_text(json.dumps(self._stats(frames), indent=4) + "\n")

    def _stats(self, frames: int) -> dict[str, Any]:
        stats = {
            layout.STATE: _vector_stats(np.concatenate([e.proprio for e in self.episodes])),
            layout.ACTION: _vector_stats(np.concatenate([e.actions for e in self.episodes])),
            layout.AUDIO: self.audio.stats(),
        }
        stats.update({layout.video_key(c): m.stats() for c, m in self.images.items()})
        steps = np.concatenate([np.arange(e.steps) for e in self.episodes])
        index_columns = {
            "timestamp": steps / self.spec.fps,
            "frame_index": steps,
            "episode_index": np.concatenate([np.full(e.steps, i)
                                             for i, e in enumerate(self.episodes)]),
            "index": np.arange(frames),
            "task_index": np.concatenate([np.full(e.steps, self.tasks[e.instruction])
                                          for e in self.episodes]),
        }
        stats.update({k: _vector_stats(v[:, None]) for k, v in index_columns.items()})
        return stats
