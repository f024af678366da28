"""Errors of audio_vla_sim; each is printed as one line by the node runtime (exit code 2)."""

from __future__ import annotations

from audio_vla_core.errors import AudioVlaError


class SimError(AudioVlaError):
    """Root of the simulator's errors."""


class RenderBackendError(SimError):
    """The offscreen OpenGL backend MuJoCo was asked to use is not available."""


class SoundLibraryError(SimError):
    """A sound library folder, its index or one of its recordings is wrong."""
