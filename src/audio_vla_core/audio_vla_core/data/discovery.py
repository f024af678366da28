"""Bag folders from the glob patterns of a training config or the command line."""

from __future__ import annotations

import glob
from collections.abc import Iterable
from pathlib import Path

from audio_vla_core.errors import ConfigError
from audio_vla_core.recording.metadata import METADATA_FILE


def is_bag(folder: Path) -> bool:
    return (folder / METADATA_FILE).is_file() or any(folder.glob("*.mcap"))


def find_bags(patterns: Iterable[str | Path]) -> list[Path]:
    """Bag folders matched by each pattern (``**`` recurses); a matched folder that is not a
    bag is searched below for bags, so ``bags/`` means every episode under it. Each pattern
    must find at least one bag; the result is sorted and without repeats."""
    found: set[Path] = set()
    for pattern in map(str, patterns):
        matched: set[Path] = set()
        for name in glob.glob(str(Path(pattern).expanduser()), recursive=True):
            path = Path(name)
            if path.is_file() and path.suffix == ".mcap":
                path = path.parent
            if not path.is_dir():
                continue
            if is_bag(path):
                matched.add(path.resolve())
            else:
                matched.update(p.parent.resolve() for p in path.rglob(METADATA_FILE))
        if not matched:
            raise ConfigError(_nothing_found(pattern))
        found |= matched
    if not found:
        raise ConfigError("no bag patterns given")
    return sorted(found)


def _nothing_found(pattern: str) -> str:
    if any(c in pattern for c in "*?["):
        return f"no bags match {pattern!r}"
    if Path(pattern).expanduser().is_dir():
        return f"{pattern}: no rosbag2 bag ({METADATA_FILE}) in or below it"
    return f"{pattern}: no such bag folder"
