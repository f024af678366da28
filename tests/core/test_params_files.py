"""The params files are the nodes' parameter schema: every config field with its default."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.launch.profile import read_params_file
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
