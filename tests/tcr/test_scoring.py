"""TCR maths and the per-task episode scorers."""

from __future__ import annotations

from dataclasses import dataclass

import pytest
from tcr_boards import CORNERS, Scene, draw_marks, render_board, to_camera, wipe_left

from audio_vla_core.tcr.scoring import (
    TASKS,
    EraseScorer,
    ScoopScorer,
    TaskConfig,
    completion_rate,
    get_task,
)


@dataclass
class Reading:
    grams: float
    stable: bool


@pytest.mark.parametrize(
    ("progress", "target", "tcr"),
    [(2.5, 5.0, 0.5), (5.0, 5.0, 1.0), (7.0, 5.0, 1.0), (-1.0, 5.0, 0.0), (3.0, 0.0, 0.0)],
)
def test_completion_rate_is_clipped_progress_over_target(progress, target, tcr) -> None:
    assert completion_rate(progress, target) == tcr


def feed(scorer: ScoopScorer, *readings: tuple[float, bool]) -> None:
    for grams, stable in readings:
        scorer.update(Reading(grams, stable))


def test_scoop_removed_counts_settled_grams_taken_from_the_bowl() -> None:
    scorer = ScoopScorer("S5GO", TaskConfig())
    feed(scorer, (80.0, False), (101.2, True), (101.21, True), (90.0, False), (96.3, True))
    score = scorer.score()
    assert (score.progress, score.target, score.unit) == (pytest.approx(4.9), 5.0, "g")
    assert score.tcr == pytest.approx(0.98) and score.success
    feed(scorer, (60.0, False))  # a spoon pressing on the bowl at the end changes nothing
    assert scorer.score().progress == pytest.approx(4.9)


def test_scoop_added_counts_grams_put_into_the_container() -> None:
    scorer = ScoopScorer("S5GO", TaskConfig(scale_mode="added"))
    feed(scorer, (12.0, True), (14.0, False), (14.5, True))
    assert scorer.score().progress == pytest.approx(2.5)
    assert scorer.score().tcr == pytest.approx(0.5) and not scorer.score().success


@pytest.mark.parametrize(("scooped", "success"), [(3.9, False), (4.0, True), (6.0, True),
                                                  (6.2, False)])
def test_scoop_success_band(scooped, success) -> None:
    scorer = ScoopScorer("S5GO", TaskConfig(target_grams=5.0, tolerance_grams=1.0))
    feed(scorer, (100.0, True), (100.0 - scooped, True))
    assert scorer.score().success is success
    assert scorer.score().tcr == pytest.approx(min(scooped / 5.0, 1.0))


def test_scoop_without_a_settled_reading_scores_zero_and_says_why() -> None:
    scorer = ScoopScorer("S5GO", TaskConfig())
    feed(scorer, (100.0, False))
    score = scorer.score()
    assert (score.tcr, score.success, score.note) == (0.0, False, "no settled scale reading")


def test_erase_scorer_in_cm2_with_success_threshold() -> None:
    labels = draw_marks(seed=2)
    given = tuple(CORNERS.ravel().tolist())
    scorer = EraseScorer("EAWM", TaskConfig(board_corners=given, baseline_frames=1,
                                            erase_success_tcr=0.9))
    assert scorer.score().note == "no baseline of the board yet"
    scorer.update(to_camera(render_board(labels), Scene(seed=1)))
    for fraction, success in ((0.5, False), (1.0, True)):
        erased, truth = wipe_left(labels, fraction)
        scorer.update(to_camera(render_board(labels, erased), Scene(seed=2)))
        score = scorer.score()
        assert score.unit == "cm^2"
        assert score.target == pytest.approx(labels.astype(bool).sum() / 100, rel=0.05)
        assert score.tcr == pytest.approx(truth, abs=0.03) and score.success is success


def test_task_registry() -> None:
    assert list(TASKS) == ["EAWM", "S5GO"]
    assert get_task("s5go").scorer is ScoopScorer
    assert get_task(" eawm ").scorer.source == "image"
    with pytest.raises(ValueError, match="unknown task 'pour'; known: EAWM, S5GO"):
        get_task("pour")


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"scale_mode": "weighed"}, "scale_mode must be one of removed, added"),
        ({"target_grams": 0.0}, "target_grams must be a finite number > 0"),
        ({"target_grams": float("nan")}, "target_grams must be a finite number > 0"),
        ({"tolerance_grams": float("inf")}, "tolerance_grams >= 0, got 5.0 and inf"),
        ({"erase_success_tcr": float("nan")}, r"erase_success_tcr must be in \(0, 1\]"),
        ({"erase_success_tcr": 1.5}, r"erase_success_tcr must be in \(0, 1\]"),
        ({"markers": ("mauve",)}, "marker colour 'mauve'"),
    ],
)
def test_task_config_validates_every_task(overrides, message) -> None:
    with pytest.raises(ValueError, match=message):
        TaskConfig(**overrides)
