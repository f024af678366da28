"""Deterministic train/validation split by episode (never by step: neighbouring steps of one
episode are near copies, so a step split would leak training data into validation).

An episode is in validation when its id hashes below ``val_fraction``, so adding recordings
never moves an existing episode between the sets. A small set whose hashes put none (or all)
in validation gives its lowest-hashed episode to validation (or its highest to training).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

from audio_vla_core.data.index import EpisodeIndex
from audio_vla_core.errors import ConfigError


def episode_hash(episode_id: str) -> float:
    """A stable pseudo-random number in [0, 1) for an episode id."""
    return int.from_bytes(hashlib.sha256(episode_id.encode()).digest()[:8], "big") / 2**64


def split_episodes(episodes: Sequence[EpisodeIndex],
                   val_fraction: float) -> tuple[list[EpisodeIndex], list[EpisodeIndex]]:
    """``(train, val)``, each in the given order; see the module docstring."""
    if not 0.0 <= val_fraction < 1.0:
        raise ConfigError(f"val_fraction must be in [0, 1), got {val_fraction}")
    ids = [e.episode_id for e in episodes]
    if len(set(ids)) != len(ids):
        raise ConfigError("two bags share an episode id; the split would not be by episode")
    hashes = [episode_hash(i) for i in ids]
    val = {i for i, h in enumerate(hashes) if h < val_fraction}
    if val_fraction > 0 and len(episodes) >= 2:
        if not val:
            val = {min(range(len(hashes)), key=hashes.__getitem__)}
        elif len(val) == len(episodes):
            val.remove(max(range(len(hashes)), key=hashes.__getitem__))
    elif len(episodes) < 2:
        val = set()
    return ([e for i, e in enumerate(episodes) if i not in val],
            [e for i, e in enumerate(episodes) if i in val])
