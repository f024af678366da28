"""Errors of audio_vla_core; every user-facing failure is one of these, printed as one line."""

from __future__ import annotations


class AudioVlaError(Exception):
    """Root of the project's errors."""


class ConfigError(AudioVlaError, ValueError):
    """A parameter, profile or config file is wrong; the message names the file, key or line."""
