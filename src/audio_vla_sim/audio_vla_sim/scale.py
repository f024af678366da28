"""The simulated food scale: vertical load on the pan -> grams, filtered and settled like a
kitchen scale (pure; the world supplies the load).

The reading is the load averaged over ``window_s``, plus the bowl's own mass (a real scale
under the bowl weighs it too), rounded to ``resolution_g``; it is stable when the means of the
window's two halves agree within ``stable_tolerance_g`` (the solver's contact forces jitter by
a few tenths of a gram around the true weight; a load that is changing moves the halves apart).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

G = 9.81


@dataclass(frozen=True)
class ScaleModelConfig:
    window_s: float = 0.3
    resolution_g: float = 0.1  # a kitchen scale
    stable_tolerance_g: float = 0.2
    tare_mass_g: float = 180.0  # the bowl, which the model makes part of the scale

    def __post_init__(self) -> None:
        if self.window_s <= 0 or self.resolution_g <= 0 or self.stable_tolerance_g < 0:
            raise ValueError("scale window and resolution must be > 0, tolerance >= 0")


@dataclass(frozen=True)
class ScaleValue:
    time: float  # simulated s
    grams: float
    stable: bool


class ScaleModel:
    def __init__(self, config: ScaleModelConfig | None = None) -> None:
        self.config = config or ScaleModelConfig()
        self._samples: deque[tuple[float, float]] = deque()

    def add(self, t: float, load_n: float) -> None:
        """One load sample (N, downward positive) at simulated time ``t``."""
        self._samples.append((t, load_n / G * 1000.0))
        while self._samples and self._samples[0][0] < t - self.config.window_s:
            self._samples.popleft()

    def reading(self) -> ScaleValue | None:
        if not self._samples:
            return None
        grams = [g for _, g in self._samples]
        mean = sum(grams) / len(grams)
        c = self.config
        half = len(grams) // 2
        stable = (self._samples[-1][0] - self._samples[0][0] >= 0.8 * c.window_s and half > 0
                  and abs(sum(grams[:half]) / half - sum(grams[half:]) / (len(grams) - half))
                  <= c.stable_tolerance_g)
        value = round((mean + c.tare_mass_g) / c.resolution_g) * c.resolution_g
        return ScaleValue(self._samples[-1][0], round(value, 6), stable)
