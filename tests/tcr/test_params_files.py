"""The params files are the nodes' parameter schema: every config field with its default."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from audio_vla_core.launch.profile import read_params_file
from audio_vla_core.nodes.tcr import TcrConfig
from audio_vla_core.tcr.scale import ScaleConfig

PARAMS = Path(__file__).resolve().parents[2] / "ros2_ws" / "params"


@pytest.mark.parametrize(("name", "config"), [("scale.yaml", ScaleConfig),
                                              ("tcr.yaml", TcrConfig)])
def test_params_file_lists_every_field_with_its_default(name, config) -> None:
    params = read_params_file(PARAMS / name)
    defaults = {f.name: f.default for f in dataclasses.fields(config)}
    assert set(params) == set(defaults)
    for key, default in defaults.items():
        value = params[key]
        expected = list(default) if isinstance(default, tuple) else default
        assert value == expected and type(value) is type(expected), key
