"""Fixtures for the TCR tests: pty scales, synthetic boards, node and CLI command lines."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

# The helper modules beside this file (as the top-level conftest does for tests/support).
sys.path.insert(0, str(Path(__file__).parent))
from tcr_pty_scale import PtyScale  # noqa: E402


@pytest.fixture
def pty_scale(tmp_path: Path) -> Iterator[Callable[..., PtyScale]]:
    """``pty_scale(line, rate_hz=25)`` -> a scale behind a pty at ``tmp_path/scaleN``."""
    made: list[PtyScale] = []

    def make(line: Callable[[int], str | None], rate_hz: float = 25.0) -> PtyScale:
        scale = PtyScale(tmp_path / f"scale{len(made)}", line, rate_hz)
        made.append(scale)
        return scale

    yield make
    for scale in made:
        scale.close()
