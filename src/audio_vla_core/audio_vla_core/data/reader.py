"""The inputs of one step of an indexed episode, read back from its bag."""

from __future__ import annotations

import numpy as np

from audio_vla_core.audio_window import AudioRing
from audio_vla_core.data.bagfile import BagFile
from audio_vla_core.data.image import image_to_rgb
from audio_vla_core.data.index import AUDIO_TYPE, IMAGE_TYPE, EpisodeIndex
from audio_vla_core.data.spec import DatasetSpec
from audio_vla_core.recording import types


class EpisodeReader:
    """Camera frames and audio windows of an :class:`EpisodeIndex`, by step.

    The audio window is :class:`AudioRing`'s, as in the policy node: the ``audio_samples``
    frames captured just before the step, from the chunks stamped at or before it; frames of
    a dropped chunk are zeros and counted as missing.
    """

    def __init__(self, episode: EpisodeIndex, spec: DatasetSpec, cache_chunks: int = 8) -> None:
        self.episode = episode
        self.spec = spec
        self.bag = BagFile(episode.files, cache_chunks)
        self._store = types.typestore()
        shortest = max(1, int(episode.audio.frames.min()))
        # chunks that can overlap one window, plus the one the window's end is mapped through
        self._audio_span = -(-spec.audio_samples // shortest) + 1

    def close(self) -> None:
        self.bag.close()

    def image(self, camera: str, step: int) -> np.ndarray:
        """Full-resolution RGB frame of ``camera`` newest at or before ``step``."""
        row = int(self.episode.frame_rows[camera][step])
        data = self.bag.read(self.episode.cameras[camera].locator(row))
        return image_to_rgb(self._store.deserialize_cdr(data, IMAGE_TYPE))

    def audio(self, step: int) -> tuple[np.ndarray, int]:
        """``(samples [channels, audio_samples] float32, missing frames)`` for ``step``."""
        spec, audio = self.spec, self.episode.audio
        newest = int(self.episode.audio_rows[step])
        ring = AudioRing(spec.sample_rate, spec.audio_channels)
        for row in range(max(0, newest - self._audio_span), newest + 1):
            msg = self._store.deserialize_cdr(self.bag.read(audio.locator(row)), AUDIO_TYPE)
            samples = np.asarray(msg.data, dtype=np.float32).reshape(-1, spec.audio_channels)
            ring.add(int(msg.first_frame), int(audio.stamps[row]), samples)
        window = ring.window(self.episode.step_time(step), spec.audio_samples)
        return np.ascontiguousarray(window.samples.T), window.missing_frames
