"""Contact samples per physics step -> sound events (pure: no MuJoCo, no ROS).

The world reports, after each physics step, every sounding contact (one whose participants
include the gripper or the tool it holds) aggregated per pair of bodies: materials, normal force,
slip speed, the size of the smaller participant and where it is. ``ContactTracker`` turns that
stream into events: an *impact* when a pair starts touching (after being apart for at least
``rearm_s``, so solver chatter is not a drum roll), and a *scrape* segment for every step a
touching pair slides faster than ``min_slip_mps`` (continuous contact, stretched to its length).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

IMPACT = "impact"
SCRAPE = "scrape"
INTERACTIONS = (IMPACT, SCRAPE)


@dataclass(frozen=True)
class ContactSample:
    key: tuple[str, str]  # the two bodies, sorted
    materials: tuple[str, str]  # sorted
    force_n: float  # normal force summed over the pair's contact points
    slip_mps: float  # tangential relative speed at the strongest contact point
    approach_mps: float  # normal closing speed at the strongest contact point (>= 0)
    size_m: float  # characteristic size of the smaller participant (pitch)
    position: tuple[float, float, float]


@dataclass(frozen=True)
class SoundEvent:
    kind: str  # IMPACT or SCRAPE
    t: float  # simulated s: onset (impact) or segment start (scrape)
    t_end: float  # = t for impacts
    key: tuple[str, str]
    materials: tuple[str, str]
    force_n: float
    speed_mps: float  # impact: approach speed; scrape: slip speed
    size_m: float
    position: tuple[float, float, float]


@dataclass(frozen=True)
class TrackerConfig:
    rearm_s: float = 0.03  # apart at least this long before a new touch is a new impact
    min_force_n: float = 0.02  # lighter touches are inaudible
    min_slip_mps: float = 0.005

    def __post_init__(self) -> None:
        if self.rearm_s < 0 or self.min_force_n < 0 or self.min_slip_mps < 0:
            raise ValueError("contact tracker thresholds must be >= 0")


@dataclass
class ContactTracker:
    config: TrackerConfig = field(default_factory=TrackerConfig)

    def __post_init__(self) -> None:
        self._last_seen: dict[tuple[str, str], float] = {}
        self._touching: set[tuple[str, str]] = set()
        self._t_prev: float | None = None
        self.impacts = 0
        self.scrape_segments = 0

    def update(self, t: float, samples: Iterable[ContactSample]) -> list[SoundEvent]:
        """Events for the step whose state is at simulated time ``t``."""
        c = self.config
        t_prev = self._t_prev if self._t_prev is not None else t
        self._t_prev = t
        events: list[SoundEvent] = []
        now_touching: set[tuple[str, str]] = set()
        for s in samples:
            if s.force_n < c.min_force_n:
                continue
            now_touching.add(s.key)
            last = self._last_seen.get(s.key)
            if s.key not in self._touching and (last is None or t - last >= c.rearm_s):
                events.append(SoundEvent(IMPACT, t, t, s.key, s.materials, s.force_n,
                                         s.approach_mps, s.size_m, s.position))
                self.impacts += 1
            elif s.key in self._touching and s.slip_mps >= c.min_slip_mps and t > t_prev:
                events.append(SoundEvent(SCRAPE, t_prev, t, s.key, s.materials, s.force_n,
                                         s.slip_mps, s.size_m, s.position))
                self.scrape_segments += 1
            self._last_seen[s.key] = t
        self._touching = now_touching
        return events
