"""Chunk executor: which target to send at each control tick. Pure logic, time passed in.

A chunk's point k is due at ``stamp + time_from_start[k]`` (chunk clock = ROS time). A chunk that
arrives while another runs takes over at its first point not yet due (points whose time has
passed are skipped), optionally blended linearly into the old one over ``blend_steps`` ticks.
Every target is clamped to the joint limits and to the maximum joint speed. If no chunk covers
"now" (and no setpoint is set), or the newest feedback is older than ``stale_after_s``, the arm
holds its last measured position: a chunk is never extrapolated. A new bus connection
(``generation``) drops everything decided before it.
"""
from __future__ import annotations

import bisect
import math
from collections import Counter
from dataclasses import dataclass, field

from piper_driver.assembly import JointSample
from piper_driver.errors import CommandRejected
from piper_driver.limits import DEFAULT_MAX_SPEED, DOF, JointLimits

_REFERENCE_TIMEOUT_S = 0.5  # an older sent target is no base for the speed limit: use feedback


@dataclass(frozen=True)
class ExecutorConfig:
    rate_hz: float = 25.0  # tick rate for setpoints and hold; chunk points tick at their own times
    blend_steps: int = 0
    stale_after_s: float = 0.05
    max_speed: tuple[float, ...] = DEFAULT_MAX_SPEED  # rad/s per joint, m/s for the gripper
    limits: JointLimits = field(default_factory=JointLimits)

    def __post_init__(self) -> None:
        if not self.rate_hz > 0:
            raise ValueError(f"control rate must be > 0 Hz, got {self.rate_hz}")
        if self.blend_steps < 0:
            raise ValueError(f"blend_steps must be >= 0, got {self.blend_steps}")
        if not self.stale_after_s > 0:
            raise ValueError(f"stale feedback timeout must be > 0 s, got {self.stale_after_s}")
        if len(self.max_speed) != DOF or not all(v > 0 and math.isfinite(v)
                                                 for v in self.max_speed):
            raise ValueError(f"max joint speed needs {DOF} finite values > 0, got {self.max_speed}")


@dataclass(frozen=True, slots=True)
class Chunk:
    """A validated action chunk: absolute due times (strictly increasing) and full targets."""

    times: tuple[float, ...]
    points: tuple[tuple[float, ...], ...]
    stamp: float
    generation: int = 0
    start_index: int = 0  # first point not yet due when the chunk was accepted

    @property
    def spacing(self) -> float:
        return self.times[-1] - self.times[-2] if len(self.times) > 1 else 0.0

    def end(self, period: float) -> float:
        """The last point stays current for one point spacing (one tick for a single point)."""
        return self.times[-1] + (self.spacing or period)

    def index_at(self, t: float) -> int:
        return bisect.bisect_right(self.times, t) - 1

    @property
    def start(self) -> float:
        return self.times[self.start_index]


@dataclass(frozen=True, slots=True)
class Command:
    """What to send now, after clamping and speed limiting."""

    positions: tuple[float, ...]
    source: str  # "chunk", "setpoint", "hold" or "stale_hold" (feedback too old)
    index: int | None
    generation: int
    clamped: tuple[tuple[int, float], ...] = ()  # (joint index, requested value) out of limits


class ChunkExecutor:
    """Not thread-safe: the control loop calls it under one lock."""

    def __init__(self, config: ExecutorConfig | None = None) -> None:
        self.config = config or ExecutorConfig()
        self.period = 1.0 / self.config.rate_hz
        self.counters: Counter[str] = Counter()
        self.armed = False
        self.mode = "disarmed"
        self._generation = 0
        self._chunks: list[Chunk] = []
        self._active: Chunk | None = None
        self._blend_from: Chunk | None = None
        self._blend_step = 0
        self._setpoint: tuple[float, ...] | None = None
        self._hold: tuple[float, ...] | None = None
        self._last_target: tuple[float, ...] | None = None
        self._last_sent = -math.inf
        self._last_tick = -math.inf
        self._planned = -math.inf

    # --- inputs ----------------------------------------------------------------------------------

    def arm(self) -> None:
        self.armed = True

    def disarm(self) -> None:
        self.armed = False
        self.mode = "disarmed"
        self._forget()

    def submit_chunk(self, chunk: Chunk, now: float) -> Chunk:
        """Accept a chunk (returned with its start index set) or raise CommandRejected."""
        self._require_armed(chunk.generation)
        start = bisect.bisect_left(chunk.times, now)
        if start == len(chunk.times):
            raise self._reject("expired", f"all {len(chunk.times)} points are already due "
                                          f"(last {now - chunk.times[-1]:.3f} s ago)")
        newest = self._chunks[-1] if self._chunks else None
        if newest is not None and chunk.stamp < newest.stamp:
            raise self._reject("out_of_order", f"chunk stamped {chunk.stamp:.3f} is older than "
                                               f"the running one ({newest.stamp:.3f})")
        accepted = Chunk(chunk.times, chunk.points, chunk.stamp, chunk.generation, start)
        superseded = [c for c in self._chunks if c is not self._active]
        self.counters["chunks_superseded"] += len(superseded)
        self.counters["points_skipped"] += start
        self._chunks = [c for c in self._chunks if c is self._active] + [accepted]
        self._setpoint = None
        self.counters["chunks_accepted"] += 1
        return accepted

    def submit_setpoint(self, target: tuple[float, ...], generation: int) -> None:
        """A persistent target (from /piper/joint_command); cancels running chunks."""
        self._require_armed(generation)
        if len(target) != DOF or not all(math.isfinite(v) for v in target):
            raise self._reject("not_finite", f"setpoint needs {DOF} finite values, got {target}")
        self._chunks, self._active, self._blend_from = [], None, None
        self._setpoint = target
        self.counters["setpoints_accepted"] += 1

    def reference(self, sample: JointSample | None) -> tuple[float, ...] | None:
        """The target the arm is heading for: last sent, else the measured position."""
        if self._last_target is not None:
            return self._last_target
        return sample.positions if sample is not None else None

    # --- scheduling ------------------------------------------------------------------------------

    def next_tick(self) -> float:
        """When to call ``step`` next: the next due point, else the next tick of the rate grid."""
        grid = self._planned + self.period
        if grid < self._last_tick:  # fell more than a period behind: resync instead of bursting
            grid = self._last_tick + self.period
        if not self.armed:
            return grid
        candidates = []
        for chunk in self._chunks:
            if chunk is self._active:
                i = chunk.index_at(self._last_tick) + 1
                candidates.append(chunk.times[i] if i < len(chunk.times)
                                  else chunk.end(self.period))
            else:
                candidates.append(max(chunk.start, self._last_tick))
        return min(candidates) if candidates else grid

    def step(self, now: float, sample: JointSample | None, feedback_age: float,
             generation: int, planned: float | None = None) -> Command | None:
        """The command for this tick, or None when nothing may be sent."""
        self._last_tick, self._planned = now, now if planned is None else planned
        self._sync(generation)
        if not self.armed:
            return None
        if sample is None or sample.generation != generation:
            self.mode = "no_feedback"
            return None
        if feedback_age > self.config.stale_after_s:
            if self._chunks or self._setpoint is not None:
                self.counters["dropped_on_stale_feedback"] += 1
                self._chunks, self._active, self._setpoint = [], None, None
            return self._finish(now, self._hold_target(sample), "stale_hold", None, sample)
        chunk = self._pick(now)
        if chunk is not None:
            index = chunk.index_at(now)
            self._hold = None
            return self._finish(now, self._blended(chunk, index, now), "chunk", index, sample)
        if self._setpoint is not None:
            self._hold = None
            return self._finish(now, self._setpoint, "setpoint", None, sample)
        return self._finish(now, self._hold_target(sample), "hold", None, sample)

    # --- internals -------------------------------------------------------------------------------

    def _require_armed(self, generation: int) -> None:
        if not self.armed:
            raise self._reject("not_enabled", "the driver is not enabled (call the enable service)")
        if generation < self._generation:
            raise self._reject("reconnected", "the bus reconnected since this command was made")
        self._sync(generation)

    def _sync(self, generation: int) -> None:
        """A new bus connection: nothing from the old one may be sent."""
        if generation != self._generation:
            dropped = len(self._chunks) + (self._setpoint is not None)
            self.counters["dropped_on_reconnect"] += dropped
            self._generation = generation
            self._forget()

    def _reject(self, reason: str, detail: str) -> CommandRejected:
        self.counters[f"rejected_{reason}"] += 1
        return CommandRejected(reason, detail)

    def _forget(self) -> None:
        self._chunks, self._active, self._blend_from = [], None, None
        self._setpoint = self._hold = self._last_target = None

    def _pick(self, now: float) -> Chunk | None:
        """Newest chunk whose first live point is due; older ones are dropped for good."""
        eligible = [c for c in self._chunks if c.start <= now]
        if not eligible:
            chunk = self._active
        else:
            chunk = eligible[-1]
            if chunk is not self._active:
                self._switch(chunk, now)
            self._chunks = self._chunks[self._chunks.index(chunk):]
        if chunk is None or now >= chunk.end(self.period):
            if chunk is not None:
                self._chunks.remove(chunk)
                self.counters["chunks_finished"] += 1
            self._active = self._blend_from = None
            return None
        return chunk

    def _switch(self, chunk: Chunk, now: float) -> None:
        old = self._active
        if old is not None and self.config.blend_steps and now < old.end(self.period):
            self._blend_from, self._blend_step = old, 0
        else:
            self._blend_from = None
        if old is not None:
            self.counters["chunk_switches"] += 1
        self._active = chunk

    def _blended(self, chunk: Chunk, index: int, now: float) -> tuple[float, ...]:
        target = chunk.points[index]
        old = self._blend_from
        if old is None:
            return target
        if now >= old.end(self.period) or old.index_at(now) < 0:
            self._blend_from = None
            return target
        n = self.config.blend_steps
        alpha = (self._blend_step + 1) / (n + 1)
        self._blend_step += 1
        if self._blend_step >= n:
            self._blend_from = None
        previous = old.points[old.index_at(now)]
        return tuple(a + alpha * (b - a) for a, b in zip(previous, target, strict=True))

    def _hold_target(self, sample: JointSample) -> tuple[float, ...]:
        if self._hold is None:
            self._hold = sample.positions
        return self._hold

    def _finish(self, now: float, target: tuple[float, ...], source: str, index: int | None,
                sample: JointSample) -> Command:
        limits = self.config.limits
        requested = target
        target, clamped = limits.clamp(target)
        self.counters["joints_clamped"] += clamped
        if self._last_target is not None and now - self._last_sent <= _REFERENCE_TIMEOUT_S:
            reference, dt = self._last_target, max(now - self._last_sent, 0.0)
        else:
            reference, dt = limits.clamp(sample.positions)[0], self.period
        limited = tuple(r + min(max(t - r, -v * dt), v * dt)
                        for t, r, v in zip(target, reference, self.config.max_speed, strict=True))
        if limited != target:
            self.counters["speed_limited"] += 1
        self._last_target, self._last_sent = limited, now
        self.mode = source
        self.counters[f"sent_{source}"] += 1
        outside = tuple((j, r) for j, (r, t) in enumerate(zip(requested, target, strict=True))
                        if r != t) if clamped else ()
        return Command(limited, source, index, self._generation, outside)
