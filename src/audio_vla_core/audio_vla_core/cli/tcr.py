"""``audio-vla tcr``: score one run offline, without ROS.

``whiteboard`` compares a photo of the board before and after an EAWM run; ``scale`` watches a
food scale for a while and scores S5GO from its settled readings. OpenCV and pyserial are
imported inside the handlers, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any


def add_parser(subparsers: Any) -> None:
    """Add the ``tcr`` subcommand to the CLI's subparsers."""
    parser = subparsers.add_parser(
        "tcr", help="score a run with the Task Completion Rate (whiteboard, scale)",
        description="Score one run offline with the Task Completion Rate.")
    commands = parser.add_subparsers(dest="tcr_command", metavar="COMMAND", required=True)

    board = commands.add_parser(
        "whiteboard", help="EAWM: marks erased between two photos of the board",
        description="Print the mark area erased between BEFORE and AFTER (progress), the mark "
                    "area in BEFORE (target) and their ratio (TCR). Parts of the board hidden "
                    "in AFTER (eraser, arm) count as not erased.")
    board.add_argument("--before", type=Path, required=True, metavar="IMG",
                       help="the board at the start (clear of the arm)")
    board.add_argument("--after", type=Path, required=True, metavar="IMG",
                       help="the board at the end, from the same camera pose")
    board.add_argument("--corners", metavar="x1,y1,x2,y2,x3,y3,x4,y4",
                       help="writing-surface corners in pixels, clockwise from the top-left "
                            "(default: detect the board in BEFORE)")
    board.add_argument("--markers", default="red,black", metavar="COLOURS",
                       help="marker colours to erase: names (red, black, blue, green) or "
                            "r/g/b triplets relative to the board white joined by '/' "
                            "(default: red,black)")
    board.add_argument("--board-mm", default="600x450", metavar="WxH",
                       help="writing-surface size in millimetres (default: 600x450)")
    board.set_defaults(func=run_whiteboard)

    scale = commands.add_parser(
        "scale", help="S5GO: grams scooped, watched on a serial food scale",
        description="Read the scale for DURATION seconds and print the settled weight at the "
                    "start and end, the grams scooped (progress) and the TCR.")
    scale.add_argument("--port", required=True, metavar="DEV", help="serial device of the scale")
    scale.add_argument("--baud", type=int, default=9600, metavar="B", help="(default: 9600)")
    scale.add_argument("--format", default="status",
                       help="line format: status, plain or sics (default: status)")
    scale.add_argument("--mode", default="removed", metavar="removed|added",
                       help="removed: the scale is under the bowl (default); added: under the "
                            "receiving container")
    scale.add_argument("--target-grams", type=float, default=5.0, metavar="G",
                       help="(default: 5)")
    scale.add_argument("--tolerance-grams", type=float, default=1.0, metavar="G",
                       help="success band around the target (default: 1)")
    scale.add_argument("--duration", type=float, required=True, metavar="S",
                       help="seconds to watch the scale")
    scale.set_defaults(func=run_scale)


def _board_size(text: str) -> tuple[float, float]:
    from audio_vla_core.errors import ConfigError

    try:
        width, height = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--board-mm must be WIDTHxHEIGHT in mm, got {text!r}") from None
    return width, height


def _markers(text: str) -> tuple[str, ...]:
    return tuple(m.strip().replace("/", ",") for m in text.split(",") if m.strip())


@contextlib.contextmanager
def _stderr_of_c_libraries() -> Iterator[list[str]]:
    """Collects what is written to file descriptor 2 meanwhile: image codecs (libpng, OpenCV's
    log) print their complaints there, which would add lines to a one-line error."""
    said: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield said
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            said.extend(sink.read().decode(errors="replace").splitlines())


def _read_image(path: Path) -> Any:
    import cv2
    import numpy as np

    from audio_vla_core.errors import AudioVlaError

    try:
        data = np.frombuffer(path.read_bytes(), np.uint8)
    except OSError as e:
        raise AudioVlaError(f"cannot read image {path}: {e.strerror}") from e
    reason = "not an image OpenCV can decode"
    with _stderr_of_c_libraries() as said:
        try:
            bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
        except cv2.error as e:  # e.g. a header claiming more pixels than OpenCV decodes
            bgr, reason = None, f"{reason} ({e.err})"
    if bgr is None:
        raise AudioVlaError(f"cannot read image {path}: {reason}")
    for line in said:  # decoded despite complaints (a damaged JPEG): let the user see them
        print(f"audio-vla tcr: warning: {path}: {line}", file=sys.stderr)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def run_whiteboard(args: argparse.Namespace) -> int:
    from audio_vla_core.errors import ConfigError
    from audio_vla_core.tcr.board import parse_corners
    from audio_vla_core.tcr.scoring import EraseScorer, TaskConfig

    width, height = _board_size(args.board_mm)
    corners = () if args.corners is None else tuple(parse_corners(args.corners).ravel().tolist())
    try:
        config = TaskConfig(board_corners=corners, board_width_mm=width, board_height_mm=height,
                            markers=_markers(args.markers), baseline_frames=1)
    except ValueError as e:
        raise ConfigError(str(e)) from e
    before, after = _read_image(args.before), _read_image(args.after)
    scorer = EraseScorer("EAWM", config)
    scorer.update(before)
    scorer.update(after)
    baseline = scorer.tracker.baseline
    assert baseline is not None
    found = "given" if corners else "detected"
    print(f"board corners ({found}): "
          + " ".join(f"({x:.1f}, {y:.1f})" for x, y in baseline.view.corners))
    score = scorer.score()
    print(f"marks at start: {score.target:.2f} cm^2 ({', '.join(config.markers)})")
    print(score.summary())
    return 0


class _ConsoleLog:
    """The reader's reports (lost, reconnected, rejected lines) as lines on stderr."""

    def __init__(self, console: Any) -> None:
        self.console = console

    def info(self, message: str) -> None:
        self.console.print(f"audio-vla tcr: {message}", markup=False, highlight=False,
                           soft_wrap=True)

    def warning(self, message: str) -> None:
        self.console.print(f"audio-vla tcr: warning: {message}", markup=False, highlight=False,
                           soft_wrap=True)


def _watch(config: Any, scorer: Any, duration: float, console: Any) -> Any:
    """Read the scale on a thread for ``duration`` s, showing the latest reading meanwhile;
    returns the (closed) reader for its counters."""
    import threading
    import time

    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from audio_vla_core.tcr.scale import ScaleReader

    latest: list[Any] = []

    def on_sample(sample: Any) -> None:
        scorer.update(sample)
        latest[:] = [sample]

    reader = ScaleReader(config, on_sample, logger=_ConsoleLog(console))
    reader.open()  # a missing port is an error before anything is shown
    stop = threading.Event()
    thread = threading.Thread(target=reader.run, args=(stop,), daemon=True)
    thread.start()
    end = time.monotonic() + duration
    columns = (TextColumn("{task.description}"), BarColumn(), TimeRemainingColumn())
    try:
        with Progress(*columns, console=console, transient=True,
                      disable=not console.is_terminal) as progress:
            bar = progress.add_task("waiting for the scale", total=duration)
            while (left := end - time.monotonic()) > 0:
                stop.wait(min(0.1, left))
                if latest:
                    s = latest[0]
                    progress.update(bar, description=(
                        f"{s.grams:9.2f} g {'settled ' if s.stable else 'unsettled'}  "
                        f"progress {scorer.score().progress:7.2f} g"))
                progress.update(bar, completed=duration - max(left, 0.0))
    finally:
        stop.set()
        thread.join(timeout=2.0)
        reader.close()
    return reader


def run_scale(args: argparse.Namespace) -> int:
    from rich.console import Console

    from audio_vla_core.errors import AudioVlaError, ConfigError
    from audio_vla_core.tcr.scale import ScaleConfig
    from audio_vla_core.tcr.scoring import ScoopScorer, TaskConfig

    if not 0 < args.duration < math.inf:
        raise ConfigError(f"--duration must be a finite number of seconds > 0, got {args.duration}")
    try:
        config = ScaleConfig(port=args.port, baud=args.baud, format=args.format)
        task = TaskConfig(target_grams=args.target_grams, tolerance_grams=args.tolerance_grams,
                          scale_mode=args.mode)
    except ValueError as e:
        raise ConfigError(str(e)) from e
    scorer = ScoopScorer("S5GO", task)
    console = Console(stderr=True)  # live progress and warnings; stdout keeps the results
    reader = _watch(config, scorer, args.duration, console)
    c = reader.counters
    print(f"scale {reader.description}: {c.readings} readings, {c.rejected} rejected lines, "
          f"{c.disconnects} disconnects")
    if scorer.start_grams is None or scorer.last_grams is None:
        raise AudioVlaError(
            f"no settled reading from {args.port} in {args.duration:g} s (check --format and "
            f"--baud; last rejected line: {c.last_rejection or 'none'})"
        )
    print(f"settled weight: start {scorer.start_grams:.2f} g, end {scorer.last_grams:.2f} g")
    print(scorer.score().summary())
    return 0
