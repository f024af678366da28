"""The MCAP files of one bag folder, in recording order.

A long episode is split into ``<name>_0.mcap``, ``<name>_1.mcap``, ... (as rosbag2 splits with
``--max-bag-duration``). Every reader takes the files from here, so a split bag, a bag whose
recorder was killed before it wrote metadata.yaml, and a single ``.mcap`` path read the same.
"""

from __future__ import annotations

import re
from pathlib import Path

from audio_vla_core.recording.errors import BagError

_NUMBER = re.compile(r"_(\d+)\.mcap$")


def _order(path: Path) -> tuple[int, str]:
    match = _NUMBER.search(path.name)
    return (int(match.group(1)) if match else -1, path.name)


def bag_files(bag: Path) -> list[Path]:
    """``bag``'s ``*.mcap`` files by split number (``_10`` after ``_9``); a file is itself."""
    if bag.is_file() and bag.suffix == ".mcap":
        return [bag]
    files = sorted(bag.glob("*.mcap"), key=_order) if bag.is_dir() else []
    if not files:
        what = "is not a bag folder" if not bag.is_dir() else "holds no .mcap file"
        raise BagError(f"{bag} {what}")
    return files
