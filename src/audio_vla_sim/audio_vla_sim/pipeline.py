"""World -> contact tracker -> contact audio, and world -> scale: the simulation outputs
assembled without ROS (the node publishes what this produces; tests run it in-process)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from audio_vla_sim.contact_audio import TABLE_MIC, AudioBlock, AudioConfig, ContactAudio
from audio_vla_sim.contacts import ContactSample, ContactTracker, TrackerConfig
from audio_vla_sim.scale import ScaleModel, ScaleModelConfig, ScaleValue
from audio_vla_sim.sound_library import SoundLibrary
from audio_vla_sim.world import Workcell

AudioSink = Callable[[AudioBlock], None]


class SimOutputs:
    """Attach to a ``Workcell``: every physics step's contacts become audio; ``tick()`` (after
    each advance) samples the scale and hands finished audio chunks to ``audio_sink``."""

    def __init__(self, world: Workcell, library: SoundLibrary, *,
                 audio: AudioConfig | None = None, tracker: TrackerConfig | None = None,
                 scale: ScaleModelConfig | None = None,
                 audio_sink: AudioSink | None = None) -> None:
        self.world = world
        self.tracker = ContactTracker(tracker or TrackerConfig())
        self.audio = ContactAudio(library, audio)
        self.scale = ScaleModel(scale)
        self.audio_sink = audio_sink
        self._table_mic = np.asarray(TABLE_MIC, dtype=float)
        world.contact_sink = self._on_contacts

    def _on_contacts(self, t: float, samples: list[ContactSample], hand: np.ndarray) -> None:
        events = self.tracker.update(t, samples)
        if not events:
            return
        mics = np.stack([hand, self._table_mic])
        for event in events:
            self.audio.add(event, mics)

    def tick(self) -> list[AudioBlock]:
        """Scale sample and the audio chunks now complete (also passed to ``audio_sink``)."""
        self.scale.add(self.world.time, self.world.scale_load())
        blocks = self.audio.pop_ready(self.world.time)
        if self.audio_sink is not None:
            for block in blocks:
                self.audio_sink(block)
        return blocks

    def scale_reading(self) -> ScaleValue | None:
        return self.scale.reading()
