"""Chunk executor: scheduling, replacement, blending, clamping, speed limit, hold (no sleeps)."""
from __future__ import annotations

import math

import pytest

from piper_driver.assembly import JointSample
from piper_driver.chunk_executor import Chunk, ChunkExecutor, ExecutorConfig
from piper_driver.errors import CommandRejected

HOME = (0.0, 0.5, -0.5, 0.0, 0.0, 0.0, 0.02)
FAST = (1000.0,) * 7  # speed limit out of the way where a test is about timing


def executor(**kw) -> ChunkExecutor:
    ex = ChunkExecutor(ExecutorConfig(**{"max_speed": FAST, **kw}))
    ex.arm()
    return ex


def fresh(positions=HOME, generation: int = 1) -> JointSample:
    return JointSample(tuple(positions), stamp=0.0, received=0.0, generation=generation)


def chunk(stamp: float, n: int = 25, j4=lambda k: 0.01 * k, generation: int = 1,
          spacing: float = 0.04) -> Chunk:
    """Joint 4 carries a value per index, so a sent target tells which point it was."""
    points = tuple((0.0, 0.5, -0.5, j4(k), 0.0, 0.0, 0.02) for k in range(n))
    return Chunk(tuple(stamp + k * spacing for k in range(n)), points, stamp, generation)


def run(ex: ChunkExecutor, until: float, sample: JointSample | None = None, age: float = 0.0,
        generation: int = 1):
    """Tick as the control loop does (at next_tick exactly) until ``until``."""
    out = []
    while (t := ex.next_tick()) < until:
        out.append((t, ex.step(t, sample or fresh(), age, generation, planned=t)))
    return out


def test_each_point_is_sent_at_stamp_plus_time_from_start() -> None:
    ex = executor()
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0), now=100.0)
    ticks = run(ex, 100.99)
    assert [round(t, 6) for t, _ in ticks] == [round(100.0 + k * 0.04, 6) for k in range(25)]
    assert [c.index for _, c in ticks] == list(range(25))
    assert [c.positions[3] for _, c in ticks] == pytest.approx([0.01 * k for k in range(25)])
    assert {c.source for _, c in ticks} == {"chunk"}


def test_points_already_due_on_arrival_are_skipped() -> None:
    ex = executor()
    ex.step(100.12, fresh(), 0.0, 1)
    accepted = ex.submit_chunk(chunk(100.0), now=100.13)  # policy latency: 130 ms
    assert accepted.start_index == 4 and ex.counters["points_skipped"] == 4
    t = ex.next_tick()
    assert t == pytest.approx(100.16)
    assert ex.step(t, fresh(), 0.0, 1, planned=t).index == 4


def test_newer_chunk_takes_over_at_its_first_point_not_yet_due() -> None:
    ex = executor()
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0), now=100.0)
    before = run(ex, 100.25)
    assert [c.index for _, c in before] == [0, 1, 2, 3, 4, 5, 6]  # 100.00 .. 100.24
    ex.submit_chunk(chunk(100.1, j4=lambda k: 1.0 + 0.01 * k), now=100.25)
    after = run(ex, 100.40)
    # B's point 4 (due 100.26) is the first one not yet due; A's 100.28 never goes out.
    assert [round(t, 6) for t, _ in after] == [100.26, 100.30, 100.34, 100.38]
    assert [c.index for _, c in after] == [4, 5, 6, 7]
    assert [c.positions[3] for _, c in after] == pytest.approx([1.04, 1.05, 1.06, 1.07])
    assert ex.counters["chunk_switches"] == 1


def test_chunk_waiting_for_its_first_point_lets_the_old_one_run() -> None:
    ex = executor()
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0), now=100.0)
    run(ex, 100.05)
    ex.submit_chunk(chunk(100.5, j4=lambda k: 1.0), now=100.06)  # starts in the future
    ticks = run(ex, 100.55)
    sources = [(round(t, 2), round(c.positions[3], 2)) for t, c in ticks]
    assert sources[:3] == [(100.08, 0.02), (100.12, 0.03), (100.16, 0.04)]
    assert sources[-3:] == [(100.48, 0.12), (100.5, 1.0), (100.54, 1.0)]


def test_blend_moves_linearly_from_old_to_new_over_n_ticks() -> None:
    ex = executor(blend_steps=3)
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0, j4=lambda k: 0.0), now=100.0)
    run(ex, 100.1)
    ex.submit_chunk(chunk(100.12, j4=lambda k: 1.0), now=100.11)
    ticks = run(ex, 100.35)
    assert [round(c.positions[3], 6) for _, c in ticks] == [0.25, 0.5, 0.75, 1.0, 1.0, 1.0]


def test_targets_are_clamped_to_the_joint_limits() -> None:
    ex = executor()
    points = ((3.0, -0.5, 0.4, 0.0, 0.0, 0.0, 0.09),)
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(Chunk((100.0,), points, 100.0, 1), now=100.0)
    command = ex.step(100.0, fresh(), 0.0, 1)
    assert command.positions == (2.618, 0.0, 0.0, 0.0, 0.0, 0.0, 0.07)
    assert ex.counters["joints_clamped"] == 4
    assert command.clamped == ((0, 3.0), (1, -0.5), (2, 0.4), (6, 0.09))


def test_targets_respect_the_maximum_joint_speed() -> None:
    ex = executor(max_speed=(1.0,) * 6 + (0.1,))
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_setpoint((1.0, 0.5, -0.5, -1.0, 0.0, 0.0, 0.06), generation=1)
    ticks = run(ex, 99.99 + 0.04 * 5.5)  # five grid ticks after the hold at 99.99
    assert [c.positions[0] for _, c in ticks] == pytest.approx([0.04, 0.08, 0.12, 0.16, 0.20])
    assert [c.positions[3] for _, c in ticks] == pytest.approx([-0.04, -0.08, -0.12, -0.16,
                                                                 -0.20])
    assert [c.positions[6] for _, c in ticks] == pytest.approx([0.024, 0.028, 0.032, 0.036,
                                                                 0.040])
    assert ex.counters["speed_limited"] == 5


def test_stale_feedback_holds_the_last_measured_position_and_drops_the_chunk() -> None:
    ex = executor()
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0), now=100.0)
    run(ex, 100.1)
    measured = (0.1, 0.6, -0.4, 0.02, 0.0, 0.0, 0.03)
    command = ex.step(100.12, fresh(measured), feedback_age=0.051, generation=1)
    assert command.source == "stale_hold" and command.positions == measured
    assert ex.counters["dropped_on_stale_feedback"] == 1
    # fresh feedback again: the dropped chunk is not resumed, the arm keeps holding
    later = run(ex, 100.3, sample=fresh((0.2,) + measured[1:]))
    assert {c.source for _, c in later} == {"hold"}
    assert {c.positions for _, c in later} == {measured}


def test_after_the_last_point_the_arm_holds_what_it_measures() -> None:
    ex = executor()
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0, n=3), now=100.0)
    ticks = run(ex, 100.2, sample=fresh((0.0, 0.5, -0.5, 0.015, 0.0, 0.0, 0.02)))
    assert [(round(t, 2), c.source) for t, c in ticks] == [
        (100.0, "chunk"), (100.04, "chunk"), (100.08, "chunk"), (100.12, "hold"),
        (100.16, "hold")]
    assert ticks[-1][1].positions[3] == 0.015  # measured, not 0.02 (last point) or beyond


def test_a_new_connection_drops_everything_from_the_old_one() -> None:
    ex = executor()
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0, j4=lambda k: 1.0), now=100.0)
    run(ex, 100.05)
    measured = (0.0, 0.5, -0.5, 0.3, 0.0, 0.0, 0.02)
    command = ex.step(100.08, fresh(measured, generation=2), 0.0, generation=2)
    assert command.source == "hold" and command.positions == measured
    assert command.generation == 2
    assert ex.counters["dropped_on_reconnect"] == 1
    with pytest.raises(CommandRejected, match="reconnected"):
        ex.submit_chunk(chunk(100.1, generation=1), now=100.1)


def test_nothing_is_sent_without_feedback_or_when_disarmed() -> None:
    ex = executor()
    assert ex.step(1.0, None, math.inf, 1) is None and ex.mode == "no_feedback"
    ex.disarm()
    assert ex.step(1.04, fresh(), 0.0, 1) is None and ex.mode == "disarmed"
    with pytest.raises(CommandRejected, match="not_enabled"):
        ex.submit_chunk(chunk(2.0), now=2.0)


@pytest.mark.parametrize(("stamp", "now", "reason"), [
    (100.0, 101.0, "expired"),  # all 25 points already due
    (99.9, 100.0, "out_of_order"),  # observed before the running chunk
])
def test_stale_or_out_of_order_chunks_are_rejected_and_counted(stamp, now, reason) -> None:
    ex = executor()
    ex.step(99.9, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(99.95, n=100), now=99.95)
    with pytest.raises(CommandRejected, match=reason):
        ex.submit_chunk(chunk(stamp), now=now)
    assert ex.counters[f"rejected_{reason}"] == 1


def test_setpoint_and_chunk_replace_each_other() -> None:
    ex = executor()
    ex.step(99.99, fresh(), 0.0, 1)
    ex.submit_chunk(chunk(100.0), now=100.0)
    run(ex, 100.05)
    target = (0.3, 0.5, -0.5, 0.0, 0.0, 0.0, 0.02)
    ex.submit_setpoint(target, generation=1)
    assert {c.source for _, c in run(ex, 100.2)} == {"setpoint"}
    ex.submit_chunk(chunk(100.2), now=100.2)
    assert {c.source for _, c in run(ex, 100.3)} == {"chunk"}


def test_without_a_chunk_ticks_follow_the_rate_grid_and_resync_when_late() -> None:
    ex = executor(rate_hz=25.0)
    ex.step(10.0, fresh(), 0.0, 1, planned=10.0)
    assert ex.next_tick() == pytest.approx(10.04)
    ex.step(10.041, fresh(), 0.0, 1, planned=10.04)  # 1 ms late: the grid keeps its phase
    assert ex.next_tick() == pytest.approx(10.08)
    ex.step(10.2, fresh(), 0.0, 1, planned=10.08)  # 120 ms late: no burst of catch-up ticks
    assert ex.next_tick() == pytest.approx(10.24)
