"""Errors of the dataset: a bag that cannot be turned into training samples."""

from __future__ import annotations

from audio_vla_core.errors import AudioVlaError


class DatasetError(AudioVlaError):
    """A bag lacks a topic, has no index, or holds messages the dataset cannot use.

    The message names the bag and what is wrong, so one line tells the user what to fix.
    """
