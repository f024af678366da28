"""Task Completion Rate: TCR = achieved progress / task target, clipped to [0, 1], per task.

Each task is an entry of :data:`TASKS`: what it observes (camera images or scale readings) and
a factory for the per-episode scorer, which is fed observations between episode start and stop
and can be asked for its score at any time (live) or at the end (final).

- EAWM, erase all whiteboard marks: progress = mark area erased (cm^2), target = mark area at
  episode start; success when at least ``erase_success_tcr`` of it is gone.
- S5GO, scoop 5 g of oatmeal: progress = settled weight taken out of the bowl since the start
  (``scale_mode`` removed: the scale is under the bowl) or put into the receiving container
  (added); success when it is within ``tolerance_grams`` of ``target_grams``. Readings taken
  while the scale is unsettled (the spoon pressing on the bowl) are ignored.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Generic, Protocol, TypeVar

import numpy as np

from audio_vla_core.tcr.whiteboard import WhiteboardConfig, WhiteboardTracker

Obs = TypeVar("Obs")  # what a scorer is fed


class Weighing(Protocol):
    """A scale reading: ScaleReading messages and ``tcr.scale.ScaleSample`` both are."""

    grams: float
    stable: bool


def completion_rate(progress: float, target: float) -> float:
    """progress / target clipped to [0, 1]; 0 when there is no target (nothing to do)."""
    if target <= 0:
        return 0.0
    return float(min(max(progress / target, 0.0), 1.0))


@dataclass(frozen=True)
class Score:
    task: str
    progress: float
    target: float
    unit: str
    success: bool
    # Why the score is what it is when it is not a plain measurement ("no baseline yet", ...).
    note: str = ""

    @property
    def tcr(self) -> float:
        return completion_rate(self.progress, self.target)

    def summary(self) -> str:
        text = (
            f"{self.task}: progress {self.progress:.2f} / {self.target:.2f} {self.unit}, "
            f"TCR {self.tcr:.3f}, {'success' if self.success else 'no success'}"
        )
        return f"{text} ({self.note})" if self.note else text


@dataclass(frozen=True)
class EraseTaskConfig(WhiteboardConfig):
    # EAWM is a success once at least this fraction of the baseline mark area is erased.
    erase_success_tcr: float = 0.95

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 < self.erase_success_tcr <= 1:
            raise ValueError(f"erase_success_tcr must be in (0, 1], got {self.erase_success_tcr}")


# How S5GO progress follows from the settled weight at the start and now.
SCALE_MODES: dict[str, Callable[[float, float], float]] = {
    "removed": lambda start, now: start - now,  # the scale is under the bowl being scooped from
    "added": lambda start, now: now - start,  # the scale is under the receiving container
}


@dataclass(frozen=True)
class ScoopTaskConfig:
    target_grams: float = 5.0
    # S5GO is a success when the scooped weight is within target_grams +- tolerance_grams.
    tolerance_grams: float = 1.0
    # removed | added (see SCALE_MODES).
    scale_mode: str = "removed"

    def __post_init__(self) -> None:
        # written so that NaN fails too
        if not (0 < self.target_grams < math.inf and 0 <= self.tolerance_grams < math.inf):
            raise ValueError(f"target_grams must be a finite number > 0 and tolerance_grams "
                             f">= 0, got {self.target_grams} and {self.tolerance_grams}")
        if self.scale_mode not in SCALE_MODES:
            raise ValueError(
                f"scale_mode must be one of {', '.join(SCALE_MODES)}, got {self.scale_mode!r}"
            )


@dataclass(frozen=True)
class TaskConfig(EraseTaskConfig, ScoopTaskConfig):
    """The settings of every task, so one config serves whichever task an episode runs."""

    def __post_init__(self) -> None:
        EraseTaskConfig.__post_init__(self)
        ScoopTaskConfig.__post_init__(self)


class EpisodeScorer(abc.ABC, Generic[Obs]):
    """Scores one episode from the observations it is fed."""

    source: ClassVar[str]  # which observations it needs: "image" or "scale"

    def __init__(self, task: str, config: TaskConfig) -> None:
        self.task = task
        self.config = config

    @abc.abstractmethod
    def update(self, observation: Obs) -> None: ...

    @abc.abstractmethod
    def score(self) -> Score: ...


class EraseScorer(EpisodeScorer[np.ndarray]):
    """EAWM from whiteboard camera frames (RGB uint8)."""

    source = "image"

    def __init__(self, task: str, config: TaskConfig) -> None:
        super().__init__(task, config)
        self.tracker = WhiteboardTracker(config)

    def update(self, observation: np.ndarray) -> None:
        self.tracker.observe(observation)

    def score(self) -> Score:
        progress = self.tracker.progress
        if progress is None:
            return Score(self.task, 0.0, 0.0, "cm^2", False, "no baseline of the board yet")
        target = progress.marks_mm2 / 100.0
        erased = progress.erased_mm2 / 100.0
        if target <= 0:
            note = "no marks on the board at the start"
        elif progress.occluded_cells:
            note = f"{progress.occluded_cells} of {progress.cells} cells occluded"
        else:
            note = ""
        success = target > 0 and completion_rate(erased, target) >= self.config.erase_success_tcr
        return Score(self.task, erased, target, "cm^2", success, note)


class ScoopScorer(EpisodeScorer[Weighing]):
    """S5GO from scale readings."""

    source = "scale"

    def __init__(self, task: str, config: TaskConfig) -> None:
        super().__init__(task, config)
        self._progress = SCALE_MODES[config.scale_mode]
        self.start_grams: float | None = None
        self.last_grams: float | None = None

    def update(self, observation: Weighing) -> None:
        if not observation.stable:
            return
        if self.start_grams is None:
            self.start_grams = float(observation.grams)
        self.last_grams = float(observation.grams)

    def score(self) -> Score:
        c = self.config
        if self.start_grams is None or self.last_grams is None:
            return Score(self.task, 0.0, c.target_grams, "g", False, "no settled scale reading")
        progress = self._progress(self.start_grams, self.last_grams)
        # (readings have 0.01 g steps; the slack keeps a band edge from failing on rounding)
        success = abs(progress - c.target_grams) <= c.tolerance_grams + 1e-9
        return Score(self.task, progress, c.target_grams, "g", success)


@dataclass(frozen=True)
class Task:
    name: str
    description: str
    scorer: type[EpisodeScorer]  # built with (task name, TaskConfig); its .source says what it eats


TASKS: dict[str, Task] = {
    t.name: t
    for t in (
        Task("EAWM", "erase all whiteboard marks (whiteboard camera)", EraseScorer),
        Task("S5GO", "scoop 5 g of oatmeal (food scale)", ScoopScorer),
    )
}


def get_task(name: str) -> Task:
    """The task by name, case-insensitively; ValueError listing the known tasks."""
    task = TASKS.get(name.strip().upper())
    if task is None:
        raise ValueError(f"unknown task {name!r}; known: {', '.join(TASKS)}")
    return task
