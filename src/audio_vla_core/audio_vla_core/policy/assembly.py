"""One observation per 25 Hz tick from streams that arrive at their own rates.

At tick time t: for each camera the latest image stamped at or before t, the newest complete
audio window (one step) ending at or before t, and the joint state stamped at or before t.
Each modality has an age limit; an observation with a stale or missing input is refused, with
the reason, instead of being handed to the model.
"""

from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass

import numpy as np

from audio_vla_core.audio_window import AudioRing

NS = 1_000_000_000


@dataclass(frozen=True)
class AgeLimits:
    image_s: float = 0.1
    audio_s: float = 0.1
    joints_s: float = 0.05


@dataclass(frozen=True)
class Assembled:
    stamp_ns: int
    images: dict[str, np.ndarray]
    audio: np.ndarray  # channels x samples float32, as the model takes it
    proprio: np.ndarray  # 7 float32
    ages_s: dict[str, float]


@dataclass(frozen=True)
class Refused:
    stamp_ns: int
    reasons: list[str]


class _Latest:
    """Stamped samples of one stream, the newest few kept; lookup of the latest at or before t."""

    def __init__(self, keep: int) -> None:
        self._stamps: deque[int] = deque(maxlen=keep)
        self._values: deque = deque(maxlen=keep)

    def add(self, stamp_ns: int, value) -> None:
        if self._stamps and stamp_ns < self._stamps[-1]:
            return  # out of order: an older sample than one already held
        self._stamps.append(stamp_ns)
        self._values.append(value)

    def at(self, t_ns: int) -> tuple[int, object] | None:
        i = bisect.bisect_right(self._stamps, t_ns) - 1
        return None if i < 0 else (self._stamps[i], self._values[i])


class ObservationAssembler:
    def __init__(
        self,
        cameras: tuple[str, ...],
        sample_rate: int,
        channels: int,
        step_frames: int,
        limits: AgeLimits = AgeLimits(),
    ) -> None:
        self.limits = limits
        self.step_frames = step_frames
        self._sr = sample_rate
        self._images = {c: _Latest(keep=30) for c in cameras}
        self._joints = _Latest(keep=400)
        self._audio = AudioRing(sample_rate, channels, capacity_s=2.0)

    def add_image(self, camera: str, stamp_ns: int, image: np.ndarray) -> None:
        self._images[camera].add(stamp_ns, image)

    def add_joints(self, stamp_ns: int, proprio: np.ndarray) -> None:
        self._joints.add(stamp_ns, proprio)

    def add_audio(self, first_frame: int, stamp_ns: int, samples: np.ndarray) -> None:
        self._audio.add(first_frame, stamp_ns, samples)

    def assemble(self, t_ns: int) -> Assembled | Refused:
        reasons: list[str] = []
        ages: dict[str, float] = {}
        images: dict[str, np.ndarray] = {}
        for camera, stream in self._images.items():
            found = stream.at(t_ns)
            if found is None:
                reasons.append(f"no {camera} image yet")
                continue
            ages[camera] = (t_ns - found[0]) / NS
            if ages[camera] > self.limits.image_s:
                reasons.append(
                    f"{camera} image is {ages[camera] * 1e3:.0f} ms old "
                    f"(limit {self.limits.image_s * 1e3:.0f} ms)"
                )
            images[camera] = found[1]
        audio = self._audio_window(t_ns, reasons, ages)
        joints = self._joints.at(t_ns)
        if joints is None:
            reasons.append("no joint state yet")
        else:
            ages["joints"] = (t_ns - joints[0]) / NS
            if ages["joints"] > self.limits.joints_s:
                reasons.append(
                    f"joint state is {ages['joints'] * 1e3:.0f} ms old "
                    f"(limit {self.limits.joints_s * 1e3:.0f} ms)"
                )
        if reasons:
            return Refused(t_ns, reasons)
        return Assembled(t_ns, images, audio, np.asarray(joints[1], np.float32), ages)

    def _audio_window(
        self, t_ns: int, reasons: list[str], ages: dict[str, float]
    ) -> np.ndarray | None:
        end = self._audio.frame_at(t_ns)
        newest = self._audio.last_frame
        if end is None or newest is None:
            reasons.append("no audio yet")
            return None
        end = min(end, newest)  # the newest complete audio at or before t
        window = self._audio.window_frames(end, self.step_frames)
        ages["audio"] = max(0.0, (self._audio.frame_at(t_ns) - end) / self._sr)
        if ages["audio"] > self.limits.audio_s:
            reasons.append(
                f"audio ends {ages['audio'] * 1e3:.0f} ms before the tick "
                f"(limit {self.limits.audio_s * 1e3:.0f} ms)"
            )
        if not window.complete:
            reasons.append(f"audio window has a gap of {window.missing_frames} frames")
        return window.samples.T.copy()
