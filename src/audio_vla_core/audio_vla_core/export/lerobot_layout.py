"""LeRobot dataset v3.0: file paths, feature descriptions and ``meta/info.json``.

Facts of the format: many episodes share one parquet file per ``data/chunk-XXX/file-YYY``
and one mp4 per camera per ``videos/<key>/chunk-XXX/file-YYY`` (an episode's frames start at
its ``from_timestamp`` in that video); ``chunks_size`` files per chunk folder; a file is
closed once it reaches its size limit in MB. Features of shape (1,) are scalar columns,
1-D ones fixed-length lists, 2-D ones nested lists; video features are not in the parquet.
"""

from __future__ import annotations

from typing import Any

from audio_vla_core.data.spec import DatasetSpec
from audio_vla_core.export.video import CODEC, PIX_FMT

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_FILE_MB = 100
VIDEO_FILE_MB = 500
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK_FILE + ".mp4"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE + ".parquet"
TASKS_PATH = "meta/tasks.parquet"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"

STATE = "observation.state"
ACTION = "action"
AUDIO = "observation.audio"
INDEX_FEATURES = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}


def video_key(camera: str) -> str:
    return f"observation.images.{camera}"


def next_file(chunk: int, file: int) -> tuple[int, int]:
    """The (chunk, file) after this one: ``CHUNKS_SIZE`` files fill a chunk folder."""
    return (chunk + 1, 0) if file == CHUNKS_SIZE - 1 else (chunk, file + 1)


def features(spec: DatasetSpec, shapes: dict[str, tuple[int, int]]) -> dict[str, Any]:
    """The ``features`` of info.json; ``shapes`` are the cameras' (height, width)."""
    joints = list(spec.joint_names)
    out: dict[str, Any] = {}
    for camera, (height, width) in shapes.items():
        out[video_key(camera)] = {
            "dtype": "video",
            "shape": [height, width, 3],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": height, "video.width": width, "video.codec": CODEC,
                "video.pix_fmt": PIX_FMT, "video.is_depth_map": False,
                "video.fps": spec.fps, "video.channels": 3, "has_audio": False,
            },
        }
    out[STATE] = {"dtype": "float32", "shape": [len(joints)], "names": joints}
    out[ACTION] = {"dtype": "float32", "shape": [len(joints)], "names": joints}
    out[AUDIO] = {
        "dtype": "float32",
        "shape": [spec.audio_channels, spec.audio_samples],
        "names": ["channels", "samples"],
        "info": {"sample_rate": spec.sample_rate,
                 "window": "the samples captured in the step's period, ending at its time"},
    }
    out.update({name: {"dtype": dtype, "shape": [1], "names": None}
                for name, dtype in INDEX_FEATURES.items()})
    return out


def info(spec: DatasetSpec, shapes: dict[str, tuple[int, int]], *, episodes: int, frames: int,
         tasks: int, robot_type: str) -> dict[str, Any]:
    return {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": robot_type,
        "total_episodes": episodes,
        "total_frames": frames,
        "total_tasks": tasks,
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILE_MB,
        "video_files_size_in_mb": VIDEO_FILE_MB,
        "fps": spec.fps,
        "splits": {"train": f"0:{episodes}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH,
        "features": features(spec, shapes),
    }
