"""Sound events -> contact-microphone audio: a 2-channel stream in 25 Hz chunks (pure).

Per event the library's sound for the material pair, interaction and force is
- amplitude-scaled by force: gain = (F / F_recorded) ** ``force_exponent`` (clipped),
- pitch-shifted by size: played ``(size_recorded / size) ** size_exponent`` times faster (a
  smaller object rings higher; band-limited resampling, cached per sound and ratio),
- for continuous contact (scrape), stretched to the contact's duration: the loopable recording
  is read on from where the pair's last segment ended, at a gain that also follows the slip
  speed, so a long wipe is one continuous sound.
Each channel is one microphone (0: on the gripper, 1: under the table); its level falls with
the distance from the contact, gain 1 / (1 + d / ``distance_scale_m``).

Samples land at frame round(t * sample_rate) of the stream whose frame 0 is simulated time 0,
so an impact's onset is within half a frame of its contact; ``pop_ready(t)`` hands out every
chunk whose frames all lie before simulated time t.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from audio_vla_sim.contacts import IMPACT, SoundEvent
from audio_vla_sim.resample import resample
from audio_vla_sim.sound_library import Sound, SoundLibrary

TABLE_MIC = (0.3, 0.0, -0.02)  # under the table top, between the board and the bowl


@dataclass(frozen=True)
class AudioConfig:
    sample_rate: int = 44100
    channels: int = 2
    step_hz: int = 25
    force_exponent: float = 0.6
    max_gain: float = 4.0
    size_exponent: float = 0.5
    scrape_speed_ref_mps: float = 0.1  # slip speed at which a scrape plays at its force gain
    distance_scale_m: float = 0.3
    master_gain: float = 0.5

    def __post_init__(self) -> None:
        if self.sample_rate <= 0 or self.step_hz <= 0 or self.sample_rate % self.step_hz:
            raise ValueError(f"sample_rate ({self.sample_rate}) must be a positive multiple of "
                             f"step_hz ({self.step_hz})")
        if self.channels not in (1, 2):
            raise ValueError(f"channels must be 1 or 2, got {self.channels}")

    @property
    def chunk_frames(self) -> int:
        return self.sample_rate // self.step_hz


@dataclass(frozen=True)
class AudioBlock:
    first_frame: int
    data: np.ndarray  # frames x channels float32 in [-1, 1]


class ContactAudio:
    def __init__(self, library: SoundLibrary, config: AudioConfig | None = None) -> None:
        self.config = c = config or AudioConfig()
        if library.sample_rate != c.sample_rate:
            raise ValueError(f"library is at {library.sample_rate} Hz, output at {c.sample_rate}")
        self.library = library
        self._buffer = np.zeros((c.sample_rate, c.channels), dtype=np.float32)  # 1 s ahead
        self._start = 0  # stream frame of _buffer[0]
        self._next_chunk = 0
        self._cursors: dict[tuple[str, str], float] = {}
        self._pitched: dict[tuple[int, float], np.ndarray] = {}
        self.events = 0
        self.clipped = 0

    # --- events ----------------------------------------------------------------------------------

    def add(self, event: SoundEvent, mic_positions: np.ndarray) -> None:
        """Mix one event; ``mic_positions`` is channels x 3 (world metres) at the event."""
        c = self.config
        interaction = IMPACT if event.kind == IMPACT else "scrape"
        sound = self.library.lookup(event.materials, interaction, event.force_n)
        gain = min((event.force_n / sound.force_n) ** c.force_exponent, c.max_gain)
        samples = self._pitch(sound, event.size_m)
        if event.kind == IMPACT:
            first = round(event.t * c.sample_rate)
            block = samples
        else:
            first = round(event.t * c.sample_rate)
            n = round(event.t_end * c.sample_rate) - first
            if n <= 0:
                return
            cursor = self._cursors.get(event.key, 0.0)
            idx = (int(cursor) + np.arange(n)) % len(samples)
            self._cursors[event.key] = (cursor + n) % len(samples)
            block = samples[idx]
            gain *= min(event.speed_mps / c.scrape_speed_ref_mps, 2.0)
        distances = np.linalg.norm(mic_positions - np.asarray(event.position), axis=1)
        channel_gain = c.master_gain * gain / (1.0 + distances / c.distance_scale_m)
        self._mix(first, block[:, None] * channel_gain[None, : c.channels].astype(np.float32))
        self.events += 1

    def _pitch(self, sound: Sound, size_m: float) -> np.ndarray:
        speed = (sound.size_m / max(size_m, 1e-4)) ** self.config.size_exponent
        speed = float(np.clip(round(speed, 2), 0.5, 2.0))
        key = (id(sound), speed)
        cached = self._pitched.get(key)
        if cached is None:
            cached = sound.samples if speed == 1.0 else resample(sound.samples, 1.0 / speed)
            self._pitched[key] = cached
        return cached

    def _mix(self, first: int, block: np.ndarray) -> None:
        if first < self._start:  # the start of this sound is already out: keep the rest
            block = block[self._start - first:]
            first = self._start
        end = first + len(block)
        needed = end - self._start
        if needed > len(self._buffer):
            grown = np.zeros((needed + self.config.sample_rate, self.config.channels),
                             dtype=np.float32)
            grown[: len(self._buffer)] = self._buffer
            self._buffer = grown
        self._buffer[first - self._start:end - self._start] += block

    # --- output ----------------------------------------------------------------------------------

    def pop_ready(self, t: float) -> list[AudioBlock]:
        """The chunks that end at or before simulated time ``t``, in order."""
        c = self.config
        n = c.chunk_frames
        out = []
        while (self._next_chunk + n) <= round(t * c.sample_rate):
            first = self._next_chunk
            offset = first - self._start
            data = self._buffer[offset:offset + n].copy()
            if data.shape[0] < n:
                data = np.vstack([data, np.zeros((n - data.shape[0], c.channels), np.float32)])
            self.clipped += int(np.count_nonzero(np.abs(data) > 1.0))
            np.clip(data, -1.0, 1.0, out=data)
            out.append(AudioBlock(first, data))
            self._next_chunk += n
        if out:
            self._discard_before(self._next_chunk)
        return out

    def _discard_before(self, frame: int) -> None:
        drop = frame - self._start
        if drop <= 0:
            return
        keep = self._buffer[drop:]
        self._buffer = np.concatenate([keep, np.zeros((drop, self.config.channels), np.float32)])
        self._start = frame
