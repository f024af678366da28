"""Episode naming and folders: ``<root>/<task>/<YYYY-MM-DD>/<episode_id>/``."""

from __future__ import annotations

import re
from datetime import datetime
from pathlib import Path

from audio_vla_core.errors import ConfigError

_TASK = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")


def check_task(task: str) -> str:
    if not _TASK.match(task):
        raise ConfigError(f"task {task!r} must be letters, digits, '_' or '-' (it names a folder)")
    return task


def episode_folder(root: Path, task: str, when: datetime) -> Path:
    """A new folder for an episode of ``task`` started at ``when``; never an existing one."""
    day = root / check_task(task) / when.strftime("%Y-%m-%d")
    base = f"{task}_{when.strftime('%Y%m%d-%H%M%S')}"
    folder, n = day / base, 1
    while folder.exists():
        n += 1
        folder = day / f"{base}_{n}"
    return folder
