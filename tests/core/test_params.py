"""ROS parameters -> validated config dataclass, on a real rclpy node."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.errors import ConfigError
from audio_vla_core.ros.params import declare_config
from contact_mic.config import ContactMicConfig


@dataclass(frozen=True)
class DemoConfig:
    rate: float = 25.0
    device: str = "system"
    channels: int = 2
    enabled: bool = True
    topics: tuple[str, ...] = ()
    gains: tuple[float, ...] = (1.0, 1.0)

    def __post_init__(self) -> None:
        if self.rate <= 0:
            raise ValueError(f"rate must be > 0, got {self.rate}")


@pytest.fixture
def make_node():
    context = Context()
    rclpy.init(context=context)
    nodes = []

    def _make(**overrides) -> Node:
        node = Node(
            "demo",
            context=context,
            parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()],
        )
        nodes.append(node)
        return node

    yield _make
    for node in nodes:
        node.destroy_node()
    rclpy.shutdown(context=context)


def test_defaults(make_node):
    assert declare_config(make_node(), DemoConfig) == DemoConfig()


def test_overrides_are_typed(make_node):
    config = declare_config(make_node(rate=30, topics=["/a", "/b"], gains=[0.5, 2.0]), DemoConfig)
    assert config.rate == 30.0 and isinstance(config.rate, float)
    assert config.topics == ("/a", "/b")
    assert config.gains == (0.5, 2.0)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"rate": "fast"}, r"parameter 'rate' of node 'demo' must be a number, got 'fast'"),
        ({"channels": 2.5}, r"parameter 'channels' of node 'demo' must be an integer, got 2.5"),
        ({"enabled": 1}, r"parameter 'enabled' of node 'demo' must be a bool, got 1"),
        ({"gains": ["x"]}, r"parameter 'gains' of node 'demo' must be a list of numbers"),
        ({"topics": [1, 2]}, r"parameter 'topics' of node 'demo' has the wrong type"),
        ({"chanels": 2}, r"node 'demo' has no parameter 'chanels'; known: channels, device"),
        ({"rate": -1.0}, r"node 'demo': rate must be > 0, got -1.0"),
    ],
)
def test_bad_parameters_name_the_parameter(make_node, overrides, message):
    with pytest.raises(ConfigError, match=message):
        declare_config(make_node(**overrides), DemoConfig)


@pytest.mark.parametrize(
    ("config", "overrides", "message"),
    [
        (CameraConfig, {"fps": math.inf}, r"fps must be >= 0\.01 and <= 1000, got inf"),
        (CameraConfig, {"fps": math.nan}, r"fps must be >= 0\.01 and <= 1000, got nan"),
        (ContactMicConfig, {"step_hz": math.inf}, r"step_hz must be > 0 and <= 1000, got inf"),
    ],
)
def test_non_finite_doubles_are_refused_naming_node_and_parameter(
    make_node, config, overrides, message
):
    with pytest.raises(ConfigError, match=rf"^node 'demo': {message}$"):
        declare_config(make_node(**overrides), config)
