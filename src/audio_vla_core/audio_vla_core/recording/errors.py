"""Errors of recording and bag handling."""

from __future__ import annotations

from audio_vla_core.errors import AudioVlaError


class RecordingError(AudioVlaError):
    """An episode could not be started, written or closed."""


class DiskFullError(RecordingError):
    """The disk filled up; the episode was stopped and what was written is kept."""


class BagError(AudioVlaError):
    """A bag folder or MCAP file is missing, corrupt or not in the expected layout."""
