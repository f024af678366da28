"""Whiteboard scorer: accuracy on synthetic boards and time per frame.

Accuracy: erased fractions 0..1 on five random boards (perspective, lighting gradient from 55 %
to 100 %, the after-photo 10 % darker, the eraser lying on marks not yet erased), with the board
corners given and detected; the error is |measured - true| erased fraction.
Speed: one 640x480 frame scored against the baseline, against rectifying the same frame alone
(the warp every board scorer needs), measured in the same run.

Run: .venv/bin/python bench/tcr/bench_whiteboard.py
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "tcr"))

from tcr_boards import (  # noqa: E402
    CORNERS,
    Scene,
    draw_marks,
    eraser_over_ink,
    render_board,
    to_camera,
    wipe_left,
)

from audio_vla_core.tcr.whiteboard import WhiteboardConfig, WhiteboardTracker  # noqa: E402

FRACTIONS = (0.0, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 1.0)
SEEDS = range(5)
GIVEN = tuple(CORNERS.ravel().tolist())


def accuracy() -> None:
    errors: dict[str, list[float]] = {"given": [], "detected": []}
    for seed in SEEDS:
        labels = draw_marks(seed)
        before = to_camera(render_board(labels), Scene(seed=seed))
        for fraction in FRACTIONS:
            erased, truth = wipe_left(labels, fraction)
            erasers = (eraser_over_ink(labels, erased),) if fraction < 0.75 else ()
            after = to_camera(render_board(labels, erased, erasers),
                              Scene(seed=seed + 100, gain=0.9))
            for mode, corners in (("given", GIVEN), ("detected", ())):
                tracker = WhiteboardTracker(
                    WhiteboardConfig(board_corners=corners, baseline_frames=1))
                tracker.observe(before)
                errors[mode].append(abs(tracker.observe(after).erased_fraction - truth))
    for mode, values in errors.items():
        print(f"accuracy, corners {mode:8}: {len(values)} boards, mean error "
              f"{100 * statistics.mean(values):.2f} %, max {100 * max(values):.2f} %")


def speed(frames: int = 60) -> None:
    labels = draw_marks(0)
    before = to_camera(render_board(labels), Scene(seed=0))
    erased, _ = wipe_left(labels, 0.5)
    after = to_camera(render_board(labels, erased, (eraser_over_ink(labels, erased),)),
                      Scene(seed=1))
    tracker = WhiteboardTracker(WhiteboardConfig(board_corners=GIVEN, baseline_frames=1))
    tracker.observe(before)
    view = tracker.baseline.view

    def timed(fn) -> float:
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            fn()
            times.append(time.perf_counter() - start)
        return statistics.median(times)

    warp = timed(lambda: view.rectify(after).astype(np.float32))
    score = timed(lambda: tracker.observe(after))
    print(f"speed: rectify only {1e3 * warp:.2f} ms/frame, full scoring {1e3 * score:.2f} "
          f"ms/frame ({score / warp:.1f}x the warp; at most {1 / score:.0f} frames/s)")


if __name__ == "__main__":
    accuracy()
    speed()
