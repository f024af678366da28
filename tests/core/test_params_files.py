"""The params files are the nodes' parameter schema: every config field with its default."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.parameters import read_params_file
from audio_vla_core.nodes.recorder import RecorderConfig
from audio_vla_core.nodes.run_summary import RunSummaryConfig
from audio_vla_core.nodes.signal_generator import SignalGeneratorConfig
from audio_vla_core.nodes.tcr import TcrConfig
from audio_vla_core.nodes.topic_monitor import TopicMonitorConfig
from audio_vla_core.policy.config import PolicyConfig
from audio_vla_core.tcr.scale import ScaleConfig
from audio_vla_sim.config import SimNodeConfig
from contact_mic.config import ContactMicConfig
from piper_driver.config import DriverConfig

PARAMS = Path(__file__).resolve().parents[2] / "ros2_ws" / "params"
CONFIGS = {
    "camera.yaml": CameraConfig,
    "contact_mic.yaml": ContactMicConfig,
    "piper_driver.yaml": DriverConfig,
    "policy.yaml": PolicyConfig,
    "recorder.yaml": RecorderConfig,
    "run_summary.yaml": RunSummaryConfig,
    "scale.yaml": ScaleConfig,
    "signal_generator.yaml": SignalGeneratorConfig,
    "tcr.yaml": TcrConfig,
    "topic_monitor.yaml": TopicMonitorConfig,
    "workcell.yaml": SimNodeConfig,
}


def test_every_params_file_is_checked() -> None:
    assert sorted(p.name for p in PARAMS.glob("*.yaml")) == sorted(CONFIGS)


@pytest.mark.parametrize(("name", "config"), CONFIGS.items())
def test_params_file_lists_every_field_with_its_default(name, config) -> None:
    params = read_params_file(PARAMS / name)
    defaults = {f.name: f.default for f in dataclasses.fields(config)}
    assert set(params) == set(defaults)
    for key, default in defaults.items():
        value = params[key]
        expected = list(default) if isinstance(default, tuple) else default
        assert value == expected and type(value) is type(expected), key


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: {ros__parameters: {}}\nb: {ros__parameters: {}}\n", r"x.yaml: a params file holds"),
        ("[gen]\n", r"x.yaml: a params file holds one node"),
        ("gen:\n  params: {}\n", r"x.yaml:1: missing 'ros__parameters' \(a mapping\)"),
        ("gen:\n  ros__parameters: [1]\n", r"x.yaml:1: missing 'ros__parameters'"),
        ("gen:\n  ros__parameters:\n    a: 1\n    fps: .nan\n",
         r"x.yaml:4: parameter 'fps' must be finite, got nan"),
        ("gen:\n  ros__parameters:\n    topic: ~\n", r"x.yaml:3: parameter 'topic' must be a bool"),
        ("gen:\n  ros__parameters:\n    g:\n      rates: [1, x]\n",
         r"x.yaml:4: parameter 'g.rates' must be .* a list of one of those, got \[1, 'x'\]"),
        ("gen:\n  ros__parameters:\n    a: 1\n    a: 2\n", r"x.yaml:4: duplicate key 'a'"),
    ],
)
def test_bad_params_file_names_file_and_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "x.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        read_params_file(path)


def test_params_file_mixing_integers_and_numbers_is_numbers(tmp_path: Path) -> None:
    path = tmp_path / "x.yaml"
    path.write_text("gen:\n  ros__parameters:\n    rates: [1, 2.5]\n")
    rates = read_params_file(path)["rates"]
    assert rates == [1.0, 2.5] and all(type(r) is float for r in rates)


def test_params_folder_is_not_read(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r": cannot read: Is a directory"):
        read_params_file(tmp_path)
