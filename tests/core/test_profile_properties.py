"""Property tests: whatever a profile file or ``--set`` holds, loading it either works or is one
`ConfigError` line; a node's parameters survive the params file the launcher writes."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.parameters import read_params_file
from audio_vla_core.launch.profile import NodeSpec, Profile, load_profile

SCHEMA = "gen:\n  ros__parameters:\n    fps: 30.0\n    width: 640\n    topic: image_raw\n" \
         "    enabled: true\n    rates: [1.0, 2.0]\n    names: []\n"
NODE_KEYS = ["name", "package", "executable", "namespace", "params", "parameters", "remappings",
             "args", "respawn", "respawn_delay", "max_respawns", "environment", "log_level", "ros",
             "stop_last"]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    ws = tmp_path_factory.mktemp("props") / "ros2_ws"
    (ws / "launch").mkdir(parents=True)
    (ws / "params").mkdir()
    (ws / "params" / "gen.yaml").write_text(SCHEMA)
    (ws / "params" / "folder").mkdir()
    return ws


def _loads_or_refuses(path: Path, workspace: Path, overrides: list[str] = ()) -> Profile | None:
    """The profile, or None after a one-line ConfigError; anything else fails the test."""
    try:
        return load_profile(str(path), workspace, overrides)
    except ConfigError as e:
        assert "\n" not in str(e) and str(e)
        return None


class Pairs(tuple):
    """A YAML mapping as (key, value) pairs: keys may repeat or be collections."""


def _emit(value: Any) -> str:
    """YAML flow text for any tree, keys that Python cannot hash (lists, mappings) included."""
    if isinstance(value, Pairs):
        return "{" + ", ".join(f"? {_emit(k)} : {_emit(v)}" for k, v in value) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_emit(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else ("-.inf" if value < 0 else ".inf")
    if isinstance(value, str) and value.startswith("!"):
        return value  # a raw token: a tag, an anchor or an alias
    return json.dumps(value)


plain = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**63), max_value=2**63 - 1)
    | st.floats()
    | st.text(max_size=20)
    | st.sampled_from(["gen.yaml", "folder", "nope.yaml", "/etc/hostname", "{run_dir}"])
)
odd = st.sampled_from([2**63, -(2**63) - 1, 10**400, "x" * 300, "a\0b", "!!int x", "!!float",
                       "!!timestamp 2020-13-45", "!!bool maybe", "!!binary x", "2020-13-45"])
scalars = st.one_of(plain, plain, plain, odd)  # odd values in one leaf of four
known_keys = st.sampled_from([*NODE_KEYS, "nodes", "requires", "description", "fps", "<<"])


def _pairs(names: st.SearchStrategy, values: st.SearchStrategy) -> st.SearchStrategy:
    return st.dictionaries(names, values, max_size=4).map(lambda d: Pairs(d.items()))


def _trees(mappings: Callable[[st.SearchStrategy], st.SearchStrategy]) -> st.SearchStrategy:
    return st.recursive(
        scalars, lambda inner: st.lists(inner, max_size=4) | mappings(inner), max_leaves=8
    )


trees = _trees(lambda inner: _pairs(known_keys | st.text(max_size=8), inner))
# Keys that YAML allows and Python cannot hash or a profile cannot use: lists, mappings, None.
hostile_trees = _trees(
    lambda inner: st.lists(st.tuples(known_keys | scalars | trees, inner), max_size=4).map(Pairs)
)


# Per node key, values near what it takes (so loading gets past the first check), or any tree.
near = {
    "namespace": st.sampled_from(["/", "cams", "/a/b", "/a//b", "", "/1x"]),
    "params": st.sampled_from(["gen.yaml", "folder", "nope.yaml", "x" * 300, "/etc/hostname"]),
    "parameters": _pairs(
        st.sampled_from(["fps", "width", "topic", "enabled", "rates", "names", "a.b", "a b"]),
        trees,
    ),
    "remappings": _pairs(st.sampled_from(["audio", "/a", "~/x", "1", ""]), scalars),
    "args": st.lists(scalars, max_size=3),
    "respawn": st.booleans(),
    "respawn_delay": st.floats() | st.integers(),
    "max_respawns": st.integers(),
    "environment": _pairs(st.sampled_from(["A", "B=", "_x", ""]), scalars),
    "log_level": st.sampled_from(["info", "DEBUG", "loud"]),
    "ros": st.booleans(),
    "stop_last": st.booleans(),
}
node = st.tuples(
    st.sampled_from(["gen", "cam", "gen", "cam", "gen", "2x", "a" * 250]),
    st.dictionaries(st.sampled_from(sorted(near)), st.none(), max_size=5).flatmap(
        lambda chosen: st.tuples(*(st.tuples(st.just(k), near[k] | trees) for k in chosen))
    ),
).map(lambda t: Pairs([("name", t[0]), ("package", "p"), ("executable", "e"), *t[1]]))
nodes = st.lists(node, min_size=1, max_size=3)
profiles = st.tuples(
    st.fixed_dictionaries(
        {},
        optional={
            "description": st.text(max_size=10) | trees,
            "requires": st.lists(st.sampled_from(["can", "gpu", "lidar"]), max_size=2) | trees,
            "environment": near["environment"] | trees,
        },
    ),
    nodes,
).map(lambda t: Pairs([*t[0].items(), ("nodes", t[1])]))
yamlish = st.lists(
    st.sampled_from(["[", "]", "{", "}", ": ", ", ", "- ", "\n", "  ", "? ", "&a ", "*a", "<<: ",
                     "!!int ", "!!str ", "nodes", "name: n", "params: gen.yaml", "'", '"', "#",
                     "|\n", ">", ".inf", "1" * 30, "~", "\t", "%YAML 1.1\n", "---\n", "\\0", "\x85",
                     "\ufeff", "é"]),
    max_size=40,
).map("".join)


@settings(max_examples=100)
@given(text=yamlish | st.text(max_size=200))
def test_any_text_loads_or_is_one_config_error(text: str, workspace: Path) -> None:
    path = workspace / "launch" / "text.yaml"
    path.write_text(text)
    _loads_or_refuses(path, workspace)


@settings(max_examples=50)
@given(data=st.binary(max_size=200))
def test_any_bytes_load_or_are_one_config_error(data: bytes, workspace: Path) -> None:
    path = workspace / "launch" / "bytes.yaml"
    path.write_bytes(data)
    _loads_or_refuses(path, workspace)


@settings(max_examples=80)
@given(doc=profiles | hostile_trees)
def test_any_document_loads_or_is_one_config_error(doc: Any, workspace: Path) -> None:
    path = workspace / "launch" / "doc.yaml"
    path.write_text(_emit(doc))
    profile = _loads_or_refuses(path, workspace)
    if profile is not None:  # what loads is what a node can take
        for spec in profile.nodes:
            assert spec.respawn_delay >= 0 and math.isfinite(spec.respawn_delay)
            assert all(isinstance(v, str) for v in spec.environment.values())
            yaml.safe_dump(spec.params_document())


names = st.sampled_from(["gen", "nope", "", "gen.", "g"])
params = st.sampled_from(["fps", "width", "topic", "enabled", "rates", "names", "", ".p", "fsp"])


@settings(max_examples=100)
@given(
    item=st.text(max_size=40)
    | st.tuples(names, params, yamlish | st.text(max_size=20)).map(
        lambda t: f"{t[0]}.{t[1]}={t[2]}"
    )
)
def test_any_override_applies_or_is_one_config_error(item: str, workspace: Path) -> None:
    path = workspace / "launch" / "base.yaml"
    path.write_text("nodes:\n  - {name: gen, package: p, executable: e, params: gen.yaml}\n")
    schema = read_params_file(workspace / "params" / "gen.yaml")
    profile = _loads_or_refuses(path, workspace, [item])
    if profile is not None:  # an applied override keeps the parameter's type
        for key, value in profile.nodes[0].parameters.items():
            assert type(value) is type(schema[key]), (key, value)


ros_scalars = (
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\0"), max_size=30),
)
ros_values = st.one_of(*ros_scalars, *(st.lists(s, max_size=4) for s in ros_scalars))
param_names = st.from_regex(r"[A-Za-z0-9_/~-]{1,8}(\.[A-Za-z0-9_/~-]{1,8}){0,2}", fullmatch=True)


@settings(max_examples=50)
@given(parameters=st.dictionaries(param_names, ros_values, max_size=6))
def test_params_file_written_for_a_node_reads_back_the_same(
    parameters: dict[str, Any], workspace: Path
) -> None:
    spec = NodeSpec(name="gen", package="p", executable="e", parameters=parameters)
    path = workspace / "params" / "written.yaml"
    path.write_text(yaml.safe_dump(spec.params_document(), sort_keys=False))
    assert _typed(read_params_file(path)) == _typed(parameters)


def _typed(value: Any) -> Any:
    """``value`` with the type of every item beside it: 1 and 1.0 and True differ."""
    if isinstance(value, dict):
        return {k: _typed(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_typed(v) for v in value]
    return type(value).__name__, value
