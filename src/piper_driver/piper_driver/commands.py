"""Incoming commands (plain data taken from ROS messages) -> validated executor inputs.

Joint names may be any subset of ``JOINT_NAMES`` in any order; joints a command leaves out keep
the current reference target. Non-finite values, unknown or duplicate names, ragged points and
unordered times are refused with a ``CommandRejected`` naming the counter it is filed under.
Out-of-limit values are not refused here: the executor clamps (and counts) them.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

from piper_driver.chunk_executor import Chunk
from piper_driver.errors import CommandRejected
from piper_driver.limits import DOF, name_index


def _indices(names: Sequence[str], reference: Sequence[float] | None) -> list[int]:
    if not names:
        raise CommandRejected("empty", "no joint names")
    try:
        indices = name_index(names)
    except ValueError as e:
        raise CommandRejected("bad_joint_names", str(e)) from e
    if reference is None and len(indices) != DOF:
        raise CommandRejected("no_reference", "a command naming only some joints needs joint "
                                              "feedback to fill in the others")
    return indices


def _fill(indices: list[int], values: Sequence[float], reference: Sequence[float] | None,
          what: str) -> tuple[float, ...]:
    if len(values) != len(indices):
        raise CommandRejected("length_mismatch", f"{what} has {len(values)} positions for "
                                                 f"{len(indices)} joint names")
    bad = [v for v in values if not math.isfinite(v)]
    if bad:
        raise CommandRejected("not_finite", f"{what} contains {bad[0]!r}")
    out = list(reference) if reference is not None else [math.nan] * DOF
    for i, v in zip(indices, values, strict=True):
        out[i] = float(v)
    return tuple(out)


def setpoint_from_joint_state(names: Sequence[str], positions: Sequence[float],
                              reference: Sequence[float] | None) -> tuple[float, ...]:
    indices = _indices(names, reference)
    return _fill(indices, positions, reference, "joint command")


def chunk_from_trajectory(names: Sequence[str], offsets: Sequence[float],
                          points: Sequence[Sequence[float]], stamp: float, now: float,
                          reference: Sequence[float] | None, generation: int) -> Chunk:
    """``offsets`` are the points' time_from_start (s); a zero ``stamp`` means "now"."""
    indices = _indices(names, reference)
    if not points:
        raise CommandRejected("empty", "trajectory has no points")
    if len(offsets) != len(points):
        raise CommandRejected("length_mismatch", "one time_from_start per point is needed")
    if not all(math.isfinite(t) for t in offsets) or offsets[0] < 0 or any(
            b <= a for a, b in zip(offsets, offsets[1:], strict=False)):
        raise CommandRejected("time_order", "time_from_start must be finite, >= 0 and strictly "
                                            f"increasing, got {list(offsets)[:5]}...")
    base = stamp if stamp > 0 else now
    filled = tuple(_fill(indices, p, reference, f"point {k}") for k, p in enumerate(points))
    return Chunk(tuple(base + t for t in offsets), filled, base, generation)
