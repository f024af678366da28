"""Episode indexes kept on disk, so a bag is scanned once, not at every training start.

An entry is an ``.npz`` named by a digest of the bag file's path, size and modification time,
its metadata.yaml's modification time and the dataset spec: re-recording, recovering or
editing a bag, or changing topics, makes a new entry. Writes go to a temporary file renamed
into place, so DDP processes indexing the same bag at once never read a half-written entry.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from audio_vla_core.data.index import (
    AudioStream,
    EpisodeIndex,
    Stream,
    build_index,
    episode_files,
)
from audio_vla_core.data.spec import DatasetSpec
from audio_vla_core.recording.metadata import METADATA_FILE

# 2: joint states with a NaN position are left out; 3: split bags (several files); 4: damaged
# chunks left out and listed
FORMAT = 4
log = logging.getLogger(__name__)
_SCALARS = ("episode_id", "task", "instruction", "success", "start_ns", "step_ns")


def entry_name(folder: Path, spec: DatasetSpec) -> str:
    stat = [(str(p.resolve()), p.stat().st_size, p.stat().st_mtime_ns)
            for p in episode_files(folder)]
    meta = folder / METADATA_FILE
    key = {"format": FORMAT, "files": stat, "spec": dataclasses.asdict(spec) | {"image_size": 0},
           "metadata": meta.stat().st_mtime_ns if meta.is_file() else None}
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:32] + ".npz"


def _arrays(index: EpisodeIndex) -> dict[str, np.ndarray]:
    arrays = {"audio_rows": index.audio_rows, "proprio": index.proprio,
              "actions": index.actions}
    for field in dataclasses.fields(AudioStream):
        arrays[f"audio/{field.name}"] = getattr(index.audio, field.name)
    for camera, stream in index.cameras.items():
        arrays[f"cameras/{camera}/stamps"] = stream.stamps
        arrays[f"cameras/{camera}/locators"] = stream.locators
        arrays[f"frame_rows/{camera}"] = index.frame_rows[camera]
    meta = {k: getattr(index, k) for k in _SCALARS}
    meta.update(folder=str(index.folder), files=[str(f) for f in index.files],
                cameras=list(index.cameras), damaged_chunks=list(index.damaged_chunks))
    arrays["meta"] = np.array(json.dumps(meta))
    return arrays


def _index(arrays: dict[str, np.ndarray]) -> EpisodeIndex:
    meta = json.loads(str(arrays["meta"]))
    cameras = meta.pop("cameras")
    return EpisodeIndex(
        folder=Path(meta.pop("folder")),
        files=tuple(Path(f) for f in meta.pop("files")),
        damaged_chunks=tuple(meta.pop("damaged_chunks")),
        cameras={c: Stream(arrays[f"cameras/{c}/stamps"], arrays[f"cameras/{c}/locators"])
                 for c in cameras},
        audio=AudioStream(**{f.name: arrays[f"audio/{f.name}"]
                             for f in dataclasses.fields(AudioStream)}),
        frame_rows={c: arrays[f"frame_rows/{c}"] for c in cameras},
        audio_rows=arrays["audio_rows"],
        proprio=arrays["proprio"],
        actions=arrays["actions"],
        **meta,
    )


def cached_index(folder: Path, spec: DatasetSpec, cache: Path | None) -> EpisodeIndex:
    """The index of ``folder``: from ``cache`` when it holds a current entry, else built (and
    stored there). ``cache=None`` always builds."""
    if cache is None:
        return build_index(folder, spec)
    path = cache / entry_name(folder, spec)
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as data:
                return _index({k: data[k] for k in data.files})
        except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as e:
            log.warning("index cache entry %s is unreadable (%s); scanning the bag again",
                        path, e)
    index = build_index(folder, spec)
    cache.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=cache, suffix=".npz.tmp")
    with os.fdopen(fd, "wb") as f:
        np.savez(f, **_arrays(index))
    os.replace(tmp, path)
    return index
