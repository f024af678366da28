"""The learning-rate schedule as a pure function of the step, so a resumed run continues it
exactly without any saved scheduler state."""

from __future__ import annotations

import math


def learning_rate(step: int, *, total: int, base: float, minimum: float = 0.0,
                  warmup: int = 0) -> float:
    """LR for update ``step`` (0-based): linear warmup over ``warmup`` updates, then a cosine
    from ``base`` down to ``minimum`` at ``total``."""
    if step < warmup:
        return base * (step + 1) / warmup
    span = max(1, total - warmup)
    progress = min(1.0, (step - warmup) / span)
    return minimum + (base - minimum) * 0.5 * (1.0 + math.cos(math.pi * progress))
