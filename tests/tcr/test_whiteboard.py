"""Whiteboard scorer on synthetic boards with a known erased fraction: perspective, a lighting
gradient, an eraser lying on the marks, the arm over the board, detected or given corners."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image
from tcr_boards import (
    CORNERS,
    FRONT_CORNERS,
    INK,
    Arm,
    Scene,
    draw_marks,
    eraser_over_ink,
    jpeg,
    render_board,
    to_camera,
    wipe_left,
)

from audio_vla_core.cli.main import main
from audio_vla_core.cli.tcr import _read_image
from audio_vla_core.errors import ConfigError
from audio_vla_core.tcr.board import BoardNotFound, detect_board, order_corners, parse_corners
from audio_vla_core.tcr.inks import parse_ink
from audio_vla_core.tcr.whiteboard import (
    WhiteboardConfig,
    WhiteboardError,
    WhiteboardTracker,
    analyse,
)

GIVEN = tuple(CORNERS.ravel().tolist())
TOLERANCE = 0.03


@pytest.fixture(scope="module")
def labels() -> np.ndarray:
    return draw_marks(seed=1)


@pytest.fixture(scope="module")
def before(labels) -> np.ndarray:
    return to_camera(render_board(labels), Scene(seed=1))


def track(before: np.ndarray, *frames: np.ndarray, **config) -> list:
    tracker = WhiteboardTracker(WhiteboardConfig(baseline_frames=1, **config))
    assert tracker.observe(before).erased_mm2 == 0
    return [tracker.observe(frame) for frame in frames]


def naive_fraction(before: np.ndarray, frame: np.ndarray) -> float:
    """What a scorer that ignored occlusion would say: every hidden mark counts as erased or
    not by what covers it."""
    tracker = WhiteboardTracker(WhiteboardConfig(baseline_frames=1, board_corners=GIVEN))
    tracker.observe(before)
    baseline = tracker.baseline
    remaining = analyse(frame, baseline, tracker.config).remaining
    return 1.0 - remaining.sum() / baseline.marks.sum()


@pytest.mark.parametrize("fraction", [0.0, 0.25, 0.5, 0.75, 1.0])
@pytest.mark.parametrize("corners", ["given", "detected"])
def test_erased_fraction_within_3_percent(labels, before, fraction, corners) -> None:
    """Perspective view, light falling from 55 % to 100 % across the image, the after-photo
    10 % darker overall, and (unless all is erased) the eraser lying on marks not yet erased."""
    erased, truth = wipe_left(labels, fraction)
    erasers = (eraser_over_ink(labels, erased),) if fraction < 1 else ()
    after = to_camera(render_board(labels, erased, erasers), Scene(seed=2, gain=0.9))
    (progress,) = track(before, after, board_corners=GIVEN if corners == "given" else ())
    assert progress.erased_fraction == pytest.approx(truth, abs=TOLERANCE)
    assert (progress.occluded_cells > 0) == bool(erasers)


def test_the_eraser_body_would_pass_for_clean_board_without_occlusion_handling(
    labels, before
) -> None:
    erased, truth = wipe_left(labels, 0.4)
    after = to_camera(render_board(labels, erased, (eraser_over_ink(labels, erased),)),
                      Scene(seed=3))
    (progress,) = track(before, after, board_corners=GIVEN)
    assert naive_fraction(before, after) > truth + TOLERANCE  # what the test guards against
    assert progress.erased_fraction == pytest.approx(truth, abs=TOLERANCE)


def test_occluded_cells_keep_their_state_over_time(labels, before) -> None:
    """30 % erased; then the arm lies over the erased part (its dark body would look like ink
    again); then 60 % erased with nothing in the way."""
    erased30, truth30 = wipe_left(labels, 0.3)
    erased60, truth60 = wipe_left(labels, 0.6)
    eraser = eraser_over_ink(labels, erased30)
    frames = [
        to_camera(render_board(labels, erased30, (eraser,)), Scene(seed=4)),
        to_camera(render_board(labels, erased30), Scene(seed=5), arm=Arm((120, 250), 110)),
        to_camera(render_board(labels, erased60), Scene(seed=6)),
    ]
    assert naive_fraction(before, frames[1]) < truth30 - TOLERANCE
    first, covered, last = track(before, *frames)
    assert first.erased_fraction == pytest.approx(truth30, abs=TOLERANCE)
    assert covered.erased_fraction == pytest.approx(truth30, abs=TOLERANCE)
    assert covered.occluded_cells > first.occluded_cells > 0
    assert last.erased_fraction == pytest.approx(truth60, abs=TOLERANCE)
    assert last.occluded_cells == 0


def test_a_median_baseline_and_jpeg_frames(labels) -> None:
    frames = [jpeg(to_camera(render_board(labels), Scene(seed=s, noise=4))) for s in range(3)]
    erased, truth = wipe_left(labels, 0.5)
    after = jpeg(to_camera(render_board(labels, erased), Scene(seed=9, noise=4)))
    tracker = WhiteboardTracker(WhiteboardConfig(baseline_frames=3))
    assert [tracker.observe(f) for f in frames[:2]] == [None, None]
    assert tracker.observe(frames[2]).erased_mm2 == 0
    assert tracker.observe(after).erased_fraction == pytest.approx(truth, abs=TOLERANCE)


def test_frames_in_any_memory_layout(labels, before) -> None:
    """Frames straight from messages are views: padded rows, or BGR reversed to RGB."""
    erased, truth = wipe_left(labels, 0.5)
    after = to_camera(render_board(labels, erased), Scene(seed=8))
    padded = np.zeros((480, 650, 3), np.uint8)
    padded[:, :640] = after[..., ::-1]
    (progress,) = track(before, padded[:, :640][..., ::-1], board_corners=GIVEN)
    assert progress.erased_fraction == pytest.approx(truth, abs=TOLERANCE)


def test_baseline_mark_area_matches_the_drawn_marks(labels, before) -> None:
    tracker = WhiteboardTracker(WhiteboardConfig(baseline_frames=1, board_corners=GIVEN))
    marks = tracker.observe(before).marks_mm2
    assert marks == pytest.approx(np.count_nonzero(labels), rel=0.05)


def test_only_the_configured_marker_colours_count(labels, before) -> None:
    red = {name: label for label, name in ((1, "red"), (2, "black"))}["red"]
    assert INK[red][0] > 0.8
    tracker = WhiteboardTracker(
        WhiteboardConfig(baseline_frames=1, board_corners=GIVEN, markers=("red",)))
    marks = tracker.observe(before).marks_mm2
    assert marks == pytest.approx(np.count_nonzero(labels == red), rel=0.05)


@pytest.mark.parametrize("pose", [CORNERS, FRONT_CORNERS])
def test_board_detection_finds_the_writing_surface(labels, pose) -> None:
    image = to_camera(render_board(labels), Scene(corners=pose, seed=7))
    assert np.abs(detect_board(image) - pose).max() < 4.0


def test_no_board_in_view_is_a_clear_error() -> None:
    wall = np.random.default_rng(0).integers(90, 110, (480, 640, 3), dtype=np.uint8)
    with pytest.raises(BoardNotFound, match="no whiteboard found: .*give the board corners"):
        detect_board(wall)
    tracker = WhiteboardTracker(WhiteboardConfig(baseline_frames=1))
    with pytest.raises(BoardNotFound):
        tracker.observe(wall)
    assert tracker.baseline is None  # the next frames start the baseline over


def test_frames_that_cannot_be_scored(labels, before) -> None:
    tracker = WhiteboardTracker(WhiteboardConfig(baseline_frames=1, board_corners=GIVEN))
    tracker.observe(before)
    with pytest.raises(WhiteboardError, match="frame is 320x240, the episode's baseline was 640x4"):
        tracker.observe(before[::2, ::2])
    with pytest.raises(WhiteboardError, match="board is not visible"):
        tracker.observe(np.zeros_like(before))
    outside = WhiteboardTracker(
        WhiteboardConfig(baseline_frames=1, board_corners=(0, 0, 700, 0, 700, 479, 0, 479)))
    with pytest.raises(WhiteboardError, match=r"reach outside the 640x480 frame"):
        outside.observe(before)


NOT_RGB8 = "expected an RGB image with 8 bits per channel, got an array of shape"


@pytest.mark.parametrize(
    ("image", "error", "message"),
    [
        (np.full((480, 1, 3), 255, np.uint8), BoardNotFound, "a 1x480 image is too small"),
        (np.full((1, 640, 3), 255, np.uint8), BoardNotFound, "a 640x1 image is too small"),
        (np.full((1, 1, 3), 255, np.uint8), BoardNotFound, "a 1x1 image is too small"),
        (np.full((31, 640, 3), 255, np.uint8), BoardNotFound, "at least 32x32 px"),
        (np.full((480, 640, 3), 255, np.uint8), BoardNotFound, "runs off the image"),
        (np.zeros((480, 640, 3), np.uint8), BoardNotFound, "runs off the image"),
        (np.zeros((0, 0, 3), np.uint8), WhiteboardError, rf"{NOT_RGB8} \(0, 0, 3\)"),
        (np.zeros((480, 640, 2), np.uint8), WhiteboardError, rf"{NOT_RGB8} \(480, 640, 2\)"),
        (np.zeros((480, 640), np.uint8), WhiteboardError, rf"{NOT_RGB8} \(480, 640\) "),
        (np.zeros((480, 640, 3), np.uint16), WhiteboardError, "and type uint16"),
        (np.zeros((480, 640, 3), np.float64), WhiteboardError, "and type float64"),
    ],
)
def test_degenerate_frames_are_a_clear_error(image, error, message) -> None:
    with pytest.raises(error, match=message):
        detect_board(image)
    with pytest.raises(error, match=message):
        WhiteboardTracker(WhiteboardConfig(baseline_frames=1)).observe(image)


def test_a_frame_of_the_wrong_type_after_the_baseline(before) -> None:
    tracker = WhiteboardTracker(WhiteboardConfig(baseline_frames=1, board_corners=GIVEN))
    tracker.observe(before)
    with pytest.raises(WhiteboardError, match="and type uint16"):
        tracker.observe(before.astype(np.uint16) * 256)
    with pytest.raises(WhiteboardError, match=NOT_RGB8):
        analyse(before[..., :2], tracker.baseline, tracker.config)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("1,2,3", "need 8 numbers"),
        ("a,b,c,d,e,f,g,h", "8 comma-separated numbers"),
        ("", "8 comma-separated numbers, got ''"),
        ("0,0,0,100,100,100,100,0", "clockwise from the top-left"),  # counter-clockwise
        ("0,0,100,100,100,0,0,100", "convex quadrilateral"),  # crossed
        ("0,0,50,50,100,100,150,150", "convex quadrilateral"),  # collinear
        ("0,0,0,0,0,0,0,0", "convex quadrilateral"),
        ("nan,0,100,0,100,100,0,100", r"finite pixel coordinates within \+-100000, got \[nan"),
        ("0,0,inf,0,100,100,0,100", r"finite pixel coordinates .*, got \[0.0, 0.0, inf"),
        ("0,0,1e39,0,100,100,0,100", "finite pixel coordinates"),  # inf as float32
    ],
)
def test_bad_corners_are_rejected(text, message) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_corners(text)


def test_corners_in_any_order_become_clockwise_from_top_left() -> None:
    shuffled = CORNERS[[2, 0, 3, 1]]
    assert np.array_equal(order_corners(shuffled), CORNERS)


def test_marker_colours_by_name_or_value() -> None:
    assert parse_ink("Red").rgb == (0.85, 0.30, 0.28)
    assert parse_ink("0.2,0.3,0.9").rgb == (0.2, 0.3, 0.9)
    with pytest.raises(ConfigError, match="neither one of black, red, blue, green nor 'r,g,b'"):
        parse_ink("purple")


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"markers": ("red", "teal")}, "marker colour 'teal'"),
        ({"markers": ()}, "markers is empty"),
        ({"board_corners": (1.0, 2.0)}, "need 8 numbers"),
        ({"mm_per_px": 20.0}, "at least 50 px"),
        ({"cell_mm": 0.5}, "cell_mm must be >= mm_per_px"),
        ({"baseline_frames": 0}, "baseline_frames must be >= 1"),
        ({"board_width_mm": float("inf")}, "board_width_mm must be a finite number, got inf"),
        ({"cell_mm": float("nan")}, "cell_mm must be a finite number, got nan"),
        ({"border_mm": "10"}, "border_mm must be a finite number, got '10'"),
        ({"board_corners": ("a",) * 8}, r"board corners must be numbers, got \['a', "),
        ({"board_width_mm": 1e9}, "at most 4000 px on each side: 1e\\+09x450 mm at 1 mm"),
        ({"board_corners": (0.0,) * 7 + (float("nan"),)}, "finite pixel coordinates"),
    ],
)
def test_config_errors(overrides, message) -> None:
    with pytest.raises(ConfigError, match=message):
        WhiteboardConfig(**overrides)


def _png(path: Path, image: np.ndarray) -> Path:
    assert cv2.imwrite(str(path), image)
    return path


def _truncated_png(path: Path) -> None:
    """Cut inside the pixel data, where libpng prints its complaint on stderr."""
    noise = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    data = cv2.imencode(".png", noise)[1].tobytes()
    path.write_bytes(data[: len(data) // 2])


def _grey_alpha_png(path: Path) -> None:
    Image.fromarray(np.full((300, 1, 2), 200, np.uint8), "LA").save(path, format="PNG")


# name -> (what writes the file, the error after "audio-vla tcr: error: ")
BAD_IMAGES = {
    "one-pixel-wide": (lambda p: _png(p, np.full((480, 1, 3), 255, np.uint8)),
                       "no whiteboard found: a 1x480 image is too small"),
    "one-pixel-high": (lambda p: _png(p, np.full((1, 640, 3), 255, np.uint8)),
                       "no whiteboard found: a 640x1 image is too small"),
    "single-colour": (lambda p: _png(p, np.full((480, 640, 3), 255, np.uint8)),
                      "no whiteboard found: the bright region at the image centre runs off"),
    "16-bit": (lambda p: _png(p, np.full((1, 640), 60000, np.uint16)),
               "no whiteboard found: a 640x1 image is too small"),
    "grey-and-alpha": (_grey_alpha_png, "no whiteboard found: a 1x300 image is too small"),
    "truncated": (_truncated_png, "cannot read image {path}: not an image OpenCV can decode"),
    "text": (lambda p: p.write_text("notes"),
             "cannot read image {path}: not an image OpenCV can decode"),
    "empty": (Path.touch, "cannot read image {path}: not an image OpenCV can decode"),
    "folder": (Path.mkdir, "cannot read image {path}: Is a directory"),
}


def _one_error_line(capfd: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Runs the command line in this process; returns its only stderr line (fd 2 included, where
    image codecs print)."""
    assert main(argv) == 2
    out, err = capfd.readouterr()
    assert out == "" and "Traceback" not in err
    (line,) = err.splitlines()
    return line


@pytest.mark.parametrize("kind", sorted(BAD_IMAGES))
def test_whiteboard_command_on_a_bad_image_is_one_line(tmp_path, capfd, kind) -> None:
    write, message = BAD_IMAGES[kind]
    path = tmp_path / "a.png"
    write(path)
    line = _one_error_line(capfd, ["tcr", "whiteboard", "--before", str(path), "--after",
                                   str(path)])
    assert line.startswith(f"audio-vla tcr: error: {message.format(path=path)}")


@pytest.mark.parametrize(
    ("corners", "message"),
    [
        ("1,2,3", "board corners need 8 numbers"),
        ("1,2,3,4,5,6,7,x", "board corners must be 8 comma-separated numbers, got '1,2,"),
        ("", "board corners must be 8 comma-separated numbers, got ''"),
        ("nan,0,100,0,100,100,0,100", "board corners must be finite pixel coordinates"),
        ("0,0,100,0,inf,100,0,100", "board corners must be finite pixel coordinates"),
        ("0,0,50,50,100,100,150,150", "board corners must form a convex quadrilateral"),
        ("0,0,100,0,100,100,0,100", "board corners [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], "
                                    "[0.0, 100.0]] reach outside the 64x48 frame"),
    ],
)
def test_whiteboard_command_with_bad_corners_is_one_line(tmp_path, capfd, corners,
                                                         message) -> None:
    image = str(_png(tmp_path / "a.png", np.full((48, 64, 3), 255, np.uint8)))
    line = _one_error_line(capfd, ["tcr", "whiteboard", "--before", image, "--after", image,
                                   "--corners", corners])
    assert line.startswith(f"audio-vla tcr: error: {message}")


def test_an_image_decoded_despite_damage_comes_with_the_codec_warning(tmp_path, capfd) -> None:
    smooth = cv2.GaussianBlur(
        np.random.default_rng(0).integers(0, 256, (48, 64, 3), dtype=np.uint8), (0, 0), 2)
    data = bytearray(cv2.imencode(".jpg", smooth)[1].tobytes())
    data[len(data) // 2] ^= 0xFF  # a flipped byte in the compressed pixels
    path = tmp_path / "a.jpg"
    path.write_bytes(data)
    assert _read_image(path).shape == (48, 64, 3)
    (warning,) = capfd.readouterr().err.splitlines()
    assert warning.startswith(f"audio-vla tcr: warning: {path}: Corrupt JPEG data: ")
