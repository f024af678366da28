"""One training sample: the observation at a step and the action chunk that follows it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Sample:
    """``actions[j]`` is the leader's position at step ``step + j``; where ``action_mask`` is
    False the episode had ended and the row repeats its last action."""

    images: dict[str, np.ndarray]  # camera -> uint8 H x W x 3 RGB
    audio: np.ndarray  # float32 [channels, samples] in [-1, 1]
    audio_missing: int  # frames of the window that were not captured (zeros)
    proprio: np.ndarray  # float32 [D]
    actions: np.ndarray  # float32 [K, D]
    action_mask: np.ndarray  # bool [K]
    instruction: str
    episode_id: str
    step: int
    time_ns: int

    def observation(self):
        """The policy's view of this step (:class:`audio_vla_core.model.Observation`)."""
        from audio_vla_core.model.observation import Observation

        return Observation(images=self.images, audio=self.audio, proprio=self.proprio,
                           instruction=self.instruction)
