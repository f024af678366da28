"""Synthetic whiteboard scenes with a known ground truth, as a fixed camera would see them.

Marks are drawn on a 600 x 450 mm board texture at 1 px/mm (labels: 0 board, 1 red, 2 black),
erased by wiping everything left of a column chosen so that a known fraction of the mark pixels
goes (leaving light residue and smears), optionally covered by an eraser lying on the board, then
warped into a 640 x 480 camera image with perspective, a wall and an aluminium frame around the
board, a lighting gradient, optics blur and sensor noise. Colours are relative to the board's
white (camera-encoded), as in :mod:`audio_vla_core.tcr.inks`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

BOARD_MM = (600, 450)
FRAME_MM = 15
IMAGE = (640, 480)
CORNERS = np.array([[78, 52], [582, 74], [566, 438], [62, 412]], dtype=np.float32)
FRONT_CORNERS = np.array([[40, 40], [600, 40], [600, 460], [40, 460]], dtype=np.float32)

BOARD_WHITE = 0.9  # absolute reflectance of the clean board (camera-encoded)
INK = {1: (0.85, 0.30, 0.28), 2: (0.22, 0.22, 0.25)}  # red, black (relative to white)
FRAME = (0.62, 0.62, 0.64)
WALL = (0.42, 0.40, 0.37)
ERASER_BODY = (0.80, 0.80, 0.82)  # light grey: over ink it looks like erased board
ERASER_HANDLE = (0.20, 0.30, 0.65)
ERASER_RIM = (0.30, 0.30, 0.32)
ARM = (0.25, 0.25, 0.27)
ARM_JOINT = (0.75, 0.75, 0.78)

WORDS = ("TASK", "AUDIO", "VLA", "ERASE", "PIPER", "MARK", "BOARD", "GRASP", "TEST")


def draw_marks(seed: int = 0) -> np.ndarray:
    """Labels (H x W int8) of handwriting-like words, lines and loops in red and black."""
    rng = np.random.default_rng(seed)
    w, h = BOARD_MM
    labels = np.zeros((h, w), np.uint8)
    for row in range(5):
        y = 70 + row * 80 + int(rng.integers(-8, 8))
        x = 40 + int(rng.integers(0, 30))
        while x < w - 140:
            word = WORDS[int(rng.integers(len(WORDS)))]
            colour = int(rng.integers(1, 3))
            scale = float(rng.uniform(1.1, 1.6))
            (tw, _), _ = cv2.getTextSize(word, cv2.FONT_HERSHEY_SIMPLEX, scale, 4)
            if x + tw > w - 35:
                break
            cv2.putText(labels, word, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 4,
                        cv2.LINE_8)
            x += tw + int(rng.integers(20, 50))
    for _ in range(4):
        p1 = (int(rng.integers(40, w - 40)), int(rng.integers(40, h - 40)))
        p2 = (int(rng.integers(40, w - 40)), int(rng.integers(40, h - 40)))
        cv2.line(labels, p1, p2, int(rng.integers(1, 3)), 5, cv2.LINE_8)
    for _ in range(3):
        centre = (int(rng.integers(80, w - 80)), int(rng.integers(80, h - 80)))
        cv2.circle(labels, centre, int(rng.integers(15, 40)), int(rng.integers(1, 3)), 4,
                   cv2.LINE_8)
    return labels


def wipe_left(labels: np.ndarray, fraction: float) -> tuple[np.ndarray, float]:
    """The region left of the column below which ``fraction`` of the mark pixels lie, and the
    exact erased fraction that gives."""
    columns = np.nonzero(labels)[1]
    if fraction <= 0:
        return np.zeros(labels.shape, bool), 0.0
    cut = int(np.quantile(columns, min(fraction, 1.0))) + 1 if fraction < 1 else labels.shape[1]
    region = np.zeros(labels.shape, bool)
    region[:, :cut] = True
    return region, float(np.count_nonzero(labels[region])) / len(columns)


@dataclass
class Eraser:
    """An eraser lying on the board (board mm): light body, dark rim, blue handle."""

    centre: tuple[float, float]
    angle_deg: float = 20.0
    size_mm: tuple[float, float] = (130.0, 55.0)

    def draw(self, board: np.ndarray) -> None:
        def box(size: tuple[float, float]) -> np.ndarray:
            return cv2.boxPoints((self.centre, size, self.angle_deg)).astype(np.int32)

        cv2.fillConvexPoly(board, box(self.size_mm), ERASER_RIM)
        inner = (self.size_mm[0] - 8, self.size_mm[1] - 8)
        cv2.fillConvexPoly(board, box(inner), ERASER_BODY)
        cv2.fillConvexPoly(board, box((self.size_mm[0] * 0.5, self.size_mm[1] * 0.35)),
                           ERASER_HANDLE)


@dataclass
class Arm:
    """The robot arm reaching in from the right edge of the image (camera pixels)."""

    tip: tuple[int, int]
    width: int = 70

    def draw(self, image: np.ndarray) -> None:
        root = (IMAGE[0] + 40, self.tip[1] + 120)
        cv2.line(image, root, self.tip, ARM, self.width)
        cv2.circle(image, self.tip, self.width // 2 + 6, ARM_JOINT, -1)


@dataclass
class Scene:
    corners: np.ndarray = field(default_factory=lambda: CORNERS.copy())
    # Lighting across the image (left, right) and down it (top, bottom), multiplied.
    gradient_x: tuple[float, float] = (0.55, 1.0)
    gradient_y: tuple[float, float] = (1.0, 0.85)
    gain: float = 1.0
    noise: float = 2.0
    seed: int = 0


def render_board(
    labels: np.ndarray,
    erased: np.ndarray | None = None,
    erasers: tuple[Eraser, ...] = (),
    seed: int = 0,
) -> np.ndarray:
    """Board texture (with its frame), relative colours, before lighting: H x W x 3 float32."""
    rng = np.random.default_rng(seed + 1000)
    w, h = BOARD_MM
    board = np.ones((h, w, 3), np.float32)
    shown = labels.copy()
    if erased is not None:
        shown[erased] = 0
    for label, colour in INK.items():
        board[shown == label] = colour
    if erased is not None:
        # Residue: a faint grey where ink was, and smears dragged across the wiped area.
        ghost = erased & (labels > 0) & (rng.random(labels.shape) < 0.35)
        board[ghost] = 0.9
        ys = np.nonzero(erased.any(axis=1))[0]
        cut = int(np.nonzero(erased.any(axis=0))[0].max()) if erased.any() else 0
        for _ in range(6 if cut else 0):
            y = int(rng.choice(ys))
            cv2.line(board, (int(rng.integers(0, max(cut - 40, 1))), y), (cut, y + 5),
                     (0.93, 0.93, 0.93), 6)
    for eraser in erasers:
        eraser.draw(board)
    framed = np.empty((h + 2 * FRAME_MM, w + 2 * FRAME_MM, 3), np.float32)
    framed[:] = np.array(FRAME) / BOARD_WHITE
    framed[FRAME_MM:-FRAME_MM, FRAME_MM:-FRAME_MM] = board
    return framed


def to_camera(framed: np.ndarray, scene: Scene, arm: Arm | None = None) -> np.ndarray:
    """Warp the framed board into the camera image with wall, lighting, blur and noise (RGB)."""
    w, h = BOARD_MM
    surface = np.array(
        [[FRAME_MM, FRAME_MM], [FRAME_MM + w, FRAME_MM], [FRAME_MM + w, FRAME_MM + h],
         [FRAME_MM, FRAME_MM + h]], dtype=np.float32)
    homography = cv2.getPerspectiveTransform(surface, scene.corners.astype(np.float32))
    width, height = IMAGE
    warped = cv2.warpPerspective(framed * BOARD_WHITE, homography, IMAGE, flags=cv2.INTER_LINEAR)
    cover = cv2.warpPerspective(np.ones(framed.shape[:2], np.float32), homography, IMAGE,
                                flags=cv2.INTER_LINEAR)[..., None]
    rng = np.random.default_rng(scene.seed)
    wall = np.array(WALL, np.float32) * (1 + 0.04 * rng.standard_normal((height, width, 1)))
    image = (cover * warped + (1 - cover) * wall).astype(np.float32)
    if arm is not None:
        arm.draw(image)
    light_x = np.linspace(*scene.gradient_x, width, dtype=np.float32)
    light_y = np.linspace(*scene.gradient_y, height, dtype=np.float32)
    image *= (light_y[:, None] * light_x[None, :] * scene.gain)[..., None]
    image = cv2.GaussianBlur(image, (0, 0), 0.7) * 255
    image += scene.noise * rng.standard_normal(image.shape).astype(np.float32)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def eraser_over_ink(
    labels: np.ndarray, erased: np.ndarray, size_mm=(110.0, 50.0), clearance_mm: int = 35
) -> Eraser:
    """An eraser (axis-aligned) where it hides the most ink that is not erased: the hardest
    place for a scorer that would take the light eraser body for clean board. It keeps
    ``clearance_mm`` from the erased part: the scorer also freezes the cells around an occluder
    (margin plus cell size), and erasure there cannot be seen in a single after-photo."""
    w, h = (int(v) for v in size_mm)
    visible = ((labels > 0) & ~erased).astype(np.float32)
    hidden = cv2.boxFilter(visible, -1, (w, h), normalize=False)
    keep_off = cv2.dilate(erased.astype(np.uint8),
                          np.ones((h + 2 * clearance_mm, w + 2 * clearance_mm), np.uint8))
    hidden[keep_off > 0] = -1
    edge = 20  # the whole eraser on the board
    hidden[: h // 2 + edge], hidden[-h // 2 - edge :] = -1, -1
    hidden[:, : w // 2 + edge], hidden[:, -w // 2 - edge :] = -1, -1
    y, x = np.unravel_index(int(np.argmax(hidden)), hidden.shape)
    assert hidden[y, x] > 0, "no room for the eraser on ink that is not erased"
    return Eraser((float(x), float(y)), angle_deg=0.0, size_mm=(float(w), float(h)))


def jpeg(image: np.ndarray, quality: int = 85) -> np.ndarray:
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR),
                            [cv2.IMWRITE_JPEG_QUALITY, quality])
    assert ok
    return cv2.cvtColor(cv2.imdecode(data, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
