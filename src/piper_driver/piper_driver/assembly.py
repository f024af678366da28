"""Grouping the frames of one bus cycle into one consistent sample."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class JointSample:
    """Positions (6 joints in rad, gripper in m) from the frames of one cycle.

    ``stamp`` is the bus receive time (epoch s) of the cycle's first frame; ``received`` the
    monotonic time the cycle completed, for staleness checks; ``generation`` the bus connection
    the frames came from.
    """

    positions: tuple[float, ...]
    stamp: float
    received: float
    velocities: tuple[float, ...] = ()
    efforts: tuple[float, ...] = ()
    generation: int = 0


class CycleAssembler(Generic[T]):
    """Collects one value per slot; completes when every slot is filled.

    A slot that arrives twice before completion means a frame of the cycle was lost: the partial
    cycle is dropped (counted in ``restarted``) and a new one starts, so values of two cycles
    are never mixed, whatever order the sender uses.
    """

    def __init__(self, slots: int) -> None:
        self._values: list[T | None] = [None] * slots
        self._filled = 0
        self._stamp = 0.0
        self.completed = 0
        self.restarted = 0

    def add(self, slot: int, value: T, stamp: float) -> tuple[list[T], float] | None:
        """Returns (values by slot, stamp of the first frame) when the cycle is complete."""
        if self._values[slot] is not None:
            self.restarted += 1
            self._reset()
        if self._filled == 0:
            self._stamp = stamp
        self._values[slot] = value
        self._filled += 1
        if self._filled < len(self._values):
            return None
        values, first = self._values, self._stamp
        self._reset()
        self.completed += 1
        return values, first  # type: ignore[return-value]

    def _reset(self) -> None:
        self._values = [None] * len(self._values)
        self._filled = 0
