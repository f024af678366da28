"""Where things stand in the workcell (world frame: arm base at the origin, x forward, z up,
table top at z = 0). One place for the model builder, the scripted expert and the tests."""

from __future__ import annotations

from dataclasses import dataclass

TASKS = ("EAWM", "S5GO")


@dataclass(frozen=True)
class Layout:
    # Whiteboard lying on the table (EAWM); the writing surface faces up.
    board_center: tuple[float, float] = (0.30, 0.12)
    board_size: tuple[float, float] = (0.30, 0.40)  # along x (depth), along y (width), m
    board_thickness: float = 0.012
    # Eraser held in the hand: felt pad half sizes (m), and its mass (kg).
    eraser_half: tuple[float, float, float] = (0.025, 0.045, 0.012)
    # Bowl of oat-like particles standing on the scale (S5GO).
    bowl_center: tuple[float, float] = (0.27, -0.19)
    bowl_radius: float = 0.042  # inner
    bowl_height: float = 0.045
    scale_height: float = 0.025
    particles: int = 45
    particle_radius: float = 0.006
    particle_mass: float = 0.001  # kg: 1 g, so 5 particles are the 5 g target
    # Container the scooped oats are dropped into (beside the scale, not on it).
    cup_center: tuple[float, float] = (0.13, -0.31)
    cup_half: float = 0.04
    # Measuring spoon held in the hand: cup inner radius and depth (m).
    spoon_radius: float = 0.016
    spoon_depth: float = 0.014

    @property
    def board_top(self) -> float:
        return self.board_thickness

    @property
    def scale_top(self) -> float:
        return self.scale_height

    def board_corners(self) -> tuple[tuple[float, float, float], ...]:
        """Writing-surface corners in the world, clockwise from top-left as the third-person
        camera (in front of the arm, looking back at it) sees the board."""
        (cx, cy), (sx, sy), z = self.board_center, self.board_size, self.board_top
        return ((cx - sx / 2, cy - sy / 2, z), (cx - sx / 2, cy + sy / 2, z),
                (cx + sx / 2, cy + sy / 2, z), (cx + sx / 2, cy - sy / 2, z))


DEFAULT_LAYOUT = Layout()
