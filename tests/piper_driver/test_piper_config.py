"""Driver parameters: readable errors for bad values, limits never wider than the arm's."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from piper_driver.config import DriverConfig
from piper_driver.limits import PIPER_LOWER, PIPER_UPPER, JointLimits


def test_defaults_are_the_real_robot() -> None:
    c = DriverConfig()
    assert (c.interface, c.channel, c.bitrate, c.control_rate_hz) == ("socketcan", "can0",
                                                                      1_000_000, 25.0)
    assert c.executor_config().limits == JointLimits(PIPER_LOWER, PIPER_UPPER)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"interface": "canbus"}, "interface 'canbus' is not a python-can interface"),
    ({"mode": "teleop"}, r"mode must be one of \('control', 'observer'\)"),
    ({"control_rate_hz": 0.0}, r"control_rate_hz must be >= 0.01 and <= 1000, got 0.0"),
    ({"speed_percent": 0}, "speed_percent must be in 1..100"),
    ({"max_joint_speed": (1.0,) * 6}, "max joint speed needs 7 finite values"),
    ({"joint_upper_limits": (3.0,) + PIPER_UPPER[1:]}, "joint1: limits .* wider than the arm's"),
    ({"joint_lower_limits": (0.5,) + PIPER_LOWER[1:],
      "joint_upper_limits": (0.4,) + PIPER_UPPER[1:]}, "not a finite, ordered range"),
    ({"reconnect_min_s": 3.0}, "reconnect_min_s <= reconnect_max_s"),
    ({"gripper_effort_nm": 6.0}, "gripper_effort_nm must be in 0..5"),
    ({"stale_feedback_s": -1.0}, "stale_feedback_s must be > 0 and <= 86400, got -1.0"),
    ({"realtime_priority": 120}, "realtime_priority must be 0"),
])
def test_bad_values_are_one_readable_error(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        DriverConfig(**kwargs)


def test_tighter_limits_are_accepted_and_clamp() -> None:
    limits = JointLimits((-1.0,) + PIPER_LOWER[1:], (1.0,) + PIPER_UPPER[1:])
    assert limits.clamp((1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))[0][0] == 1.0


def test_params_file_lists_every_parameter_with_its_default() -> None:
    path = Path(__file__).resolve().parents[2] / "ros2_ws" / "params" / "piper_driver.yaml"
    params = yaml.safe_load(path.read_text())["piper_driver"]["ros__parameters"]
    defaults = {f.name: getattr(DriverConfig(), f.name) for f in dataclasses.fields(DriverConfig)}
    assert set(params) == set(defaults)
    for name, value in params.items():
        expected = defaults[name]
        assert (list(expected) if isinstance(expected, tuple) else expected) == value, name
