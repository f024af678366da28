"""Fixtures for the workcell tests: the shipped sound library, loaded once."""

from __future__ import annotations

import pytest

import audio_vla_sim  # noqa: F401  (picks the offscreen GL backend before mujoco is imported)
from audio_vla_sim.sound_library import SoundLibrary, shipped_library_path


@pytest.fixture(scope="session")
def library() -> SoundLibrary:
    return SoundLibrary.load(shipped_library_path(), 44100)
