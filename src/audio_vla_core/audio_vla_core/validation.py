"""Checks for the nodes' config dataclasses: one ValueError naming the parameter and its value.

A ROS parameter can be any double (``.inf`` and ``.nan`` in a params file or a ``-p`` override)
and any 64-bit integer. NaN passes every ``x <= 0`` test, and inf or a huge value overflows the
timer, sleep or wait that a rate, period or timeout becomes (an OverflowError in a thread, or a
timer that fires without pause). So each number is checked against a finite closed range, which
NaN and inf both fall outside. ``ros.params.declare_config`` turns the ValueError into a
ConfigError naming the node.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

# Longest period, timeout, back-off or file split a node accepts: a day, far more than any needs.
MAX_SECONDS = 86_400.0
# Timer rates (frames, control ticks, audio blocks): from one per 100 s to 1 kHz.
MIN_RATE_HZ = 0.01
MAX_RATE_HZ = 1000.0
MAX_IMAGE_SIDE = 8192  # pixels (8K video is 7680 x 4320)
MAX_AUDIO_CHANNELS = 64
MAX_SAMPLE_RATE = 768_000  # the fastest audio converters
# rmw refuses names over 247 characters once the namespace is prepended; leave room for one.
MAX_TOPIC_LENGTH = 200

_TOKEN = r"[A-Za-z_][A-Za-z0-9_]*"
_TOPIC = re.compile(rf"(~/|/)?{_TOKEN}(/{_TOKEN})*")
_SHOWN = 60  # characters of a rejected string quoted in a message


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:.6g}"


def _shown(text: str) -> str:
    return repr(text) if len(text) <= _SHOWN else repr(text[:_SHOWN]) + "..."


def check_range(name: str, value: float, low: float, high: float, *,
                low_open: bool = False) -> None:
    """ValueError unless ``low <= value <= high`` (``low < value`` with ``low_open``)."""
    above = value > low if low_open else value >= low
    if not (above and value <= high):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {_number(low)} and "
                         f"<= {_number(high)}, got {value!r}")


def check_positive(name: str, value: float, high: float) -> None:
    """ValueError unless ``0 < value <= high``."""
    check_range(name, value, 0, high, low_open=True)


def check_period(name: str, value: float) -> None:
    """A period, timeout or back-off in seconds: ``0 < value <= MAX_SECONDS``."""
    check_positive(name, value, MAX_SECONDS)


def check_rate(name: str, value: float, high: float = MAX_RATE_HZ) -> None:
    """A timer rate in Hz: ``MIN_RATE_HZ <= value <= high``."""
    check_range(name, value, MIN_RATE_HZ, high)


def check_name(name: str, value: str) -> None:
    """ValueError if ``value`` is empty or blank where a name is needed."""
    if not value.strip():
        raise ValueError(f"{name} must not be empty, got {value!r}")


def check_names(name: str, values: Sequence[str]) -> None:
    """Every entry a name, and no name twice."""
    for i, value in enumerate(values):
        check_name(f"{name}[{i}]", value)
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise ValueError(f"{name} lists {', '.join(map(repr, repeated))} more than once")


def check_topic(name: str, value: str) -> None:
    """A ROS topic (or node) name rclpy accepts: '/'-separated parts of letters, digits and '_'
    that do not start with a digit, absolute, relative or private (``~/``)."""
    if len(value) > MAX_TOPIC_LENGTH or not _TOPIC.fullmatch(value):
        raise ValueError(
            f"{name} must be a ROS topic name ('/'-separated parts of letters, digits and '_', "
            f"none starting with a digit, at most {MAX_TOPIC_LENGTH} characters), "
            f"got {_shown(value)}"
        )


def check_topics(name: str, values: Sequence[str]) -> None:
    for i, value in enumerate(values):
        check_topic(f"{name}[{i}]", value)
