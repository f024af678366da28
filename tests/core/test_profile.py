"""Launch profiles: parsing, schema checks against params files, overrides, errors with lines."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.executables import resolve_executable
from audio_vla_core.launch.profile import NodeSpec, find_workspace, load_profile
from audio_vla_core.launch.ros_launch import (
    node_action_arguments,
    process_action_arguments,
    profile_defaults,
)
from audio_vla_core.launch.supervisor import node_environment

REPO = Path(__file__).resolve().parents[2]
WORKSPACE = REPO / "ros2_ws"


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    ws = tmp_path / "ros2_ws"
    (ws / "launch").mkdir(parents=True)
    (ws / "params").mkdir()
    (ws / "params" / "gen.yaml").write_text(
        textwrap.dedent("""\
        gen:
          ros__parameters:
            fps: 30.0
            width: 640
            topic: image_raw
            enabled: true
            rates: [1.0, 2.0]
            nested:
              gain: 2
        """)
    )
    return ws


def write(ws: Path, name: str, text: str) -> str:
    (ws / "launch" / f"{name}.yaml").write_text(textwrap.dedent(text))
    return name


BASIC = """\
    description: test
    environment:
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    nodes:
      - name: gen
        package: audio_vla_core
        executable: signal_generator_node
        namespace: cams
        params: gen.yaml
        parameters: {fps: 15}
        remappings: {audio: /contact_mic/audio}
    """


def test_shipped_profiles_parse():
    for path in sorted((WORKSPACE / "launch").glob("*.yaml")):
        profile = load_profile(path.stem, WORKSPACE)
        assert profile.nodes, path
        assert (path.with_suffix("").with_suffix(".launch.py")).is_file() or path.with_name(
            f"{path.stem}.launch.py"
        ).is_file(), f"{path.stem} has no .launch.py"


def test_profile_merges_params_file_inline_and_set(workspace: Path):
    name = write(workspace, "basic", BASIC)
    profile = load_profile(
        name, workspace, ["gen.width=320", "gen.nested.gain=3", "gen.rates=[4, 5.5]"]
    )
    (spec,) = profile.nodes
    assert spec.namespace == "/cams"
    assert spec.parameters == {
        "fps": 15.0,
        "width": 320,
        "topic": "image_raw",
        "enabled": True,
        "rates": [4, 5.5],
        "nested.gain": 3,
    }
    assert isinstance(spec.parameters["fps"], float)
    assert spec.params_document() == {"/**": {"ros__parameters": dict(spec.parameters)}}
    args = spec.ros_args(Path("/tmp/p.yaml"))
    assert args[:5] == ["--ros-args", "-r", "__node:=gen", "-r", "__ns:=/cams"]
    assert args[-2:] == ["-r", "audio:=/contact_mic/audio"]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "gen.fps=fast",
            r"--set 'gen.fps=fast': parameter 'fps' must be a number \(like 15.0\), got 'fast'",
        ),
        ("gen.enabled=1", r"parameter 'enabled' must be a bool"),
        ("gen.width=2.5", r"parameter 'width' must be an integer"),
        ("gen.rates=[a]", r"parameter 'rates' must be a list of numbers"),
        (
            "gen.fsp=2",
            r"node 'gen' has no parameter 'fsp'; "
            r"known: enabled, fps, nested.gain, rates, topic, width",
        ),
        ("cam.fps=2", r"profile 'basic' has no node 'cam'; nodes: gen"),
        ("gen=2", r"expected NODE.PARAM=VALUE"),
        ("gen.fps", r"expected NODE.PARAM=VALUE"),
    ],
)
def test_bad_overrides_name_the_key(workspace: Path, override: str, message: str):
    name = write(workspace, "basic", BASIC)
    with pytest.raises(ConfigError, match=message):
        load_profile(name, workspace, [override])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("nodes: [\n  - name: a\n   bad", r"basic.yaml:2: invalid YAML: expected the node content"),
        (
            "nodes:\n  - name: gen\n    package: p\n    executable: e\n    respwan: true\n",
            r"basic.yaml:5: unknown node key 'respwan'; known: args, environment",
        ),
        ("description: x\nnodez: []\n", r"basic.yaml:2: unknown profile key 'nodez'"),
        ("description: x\n", r"'nodes' must be a non-empty list"),
        ("nodes:\n  - name: gen\n    executable: e\n", r"basic.yaml:2: node entry needs 'package'"),
        (
            "nodes:\n  - {name: gen, package: p, executable: e, params: gen.yaml,"
            " parameters: {fps: x}}\n",
            r"basic.yaml:2: node 'gen': parameter 'fps' must be a number",
        ),
        (
            "nodes:\n  - {name: gen, package: p, executable: e, params: nope.yaml}\n",
            r"params file .*nope.yaml does not exist",
        ),
        (
            "requires: [lidar]\nnodes:\n  - {name: gen, package: p, executable: e}\n",
            r"basic.yaml:1: unknown requirement 'lidar'; known: can, audio, camera, gpu",
        ),
        (
            "nodes:\n  - {name: a, package: p, executable: e}\n"
            "  - {name: a, package: p, executable: e}\n",
            r"node name\(s\) used twice: a",
        ),
        (
            "nodes:\n  - {name: 2cam, package: p, executable: e}\n",
            r"node name '2cam' is not a valid ROS name",
        ),
        (
            "nodes:\n  - {name: a, package: p, executable: e, respawn: yes please}\n",
            r"'respawn' must be true or false",
        ),
    ],
)
def test_bad_profiles_name_file_and_line(workspace: Path, text: str, message: str):
    (workspace / "launch" / "basic.yaml").write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_profile("basic", workspace)


def test_unknown_profile_lists_available(workspace: Path):
    write(workspace, "basic", BASIC)
    with pytest.raises(ConfigError, match=r"unknown profile 'robto'; available: basic"):
        load_profile("robto", workspace)


def test_missing_executable_is_named():
    spec = NodeSpec(name="cam", package="nopkg", executable="no_such_node_exe")
    with pytest.raises(
        ConfigError,
        match=r"node 'cam': executable 'no_such_node_exe' of package 'nopkg' is not installed",
    ):
        resolve_executable(spec)


def test_executable_found_where_ros2_run_looks():
    spec = NodeSpec(name="gen", package="audio_vla_core", executable="signal_generator_node")
    assert resolve_executable(spec).endswith("lib/audio_vla_core/signal_generator_node")


def test_environment_precedence(workspace: Path):
    profile = load_profile(write(workspace, "basic", BASIC), workspace)
    spec = profile.nodes[0]
    env = node_environment(profile, spec, {"PATH": "/bin"})
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith("fastdds_localhost.xml")
    caller = node_environment(
        profile,
        spec,
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "FASTRTPS_DEFAULT_PROFILES_FILE": "/x.xml"},
    )
    assert caller["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert caller["FASTRTPS_DEFAULT_PROFILES_FILE"] == "/x.xml"


def test_launch_py_arguments_match_the_profile():
    profile = load_profile("smoke", WORKSPACE)
    spec = profile.node("topic_monitor")
    kwargs = node_action_arguments(spec)
    assert kwargs["package"] == "audio_vla_core"
    assert kwargs["executable"] == "topic_monitor_node"
    assert kwargs["name"] == "topic_monitor"
    assert kwargs["parameters"][0]["expected_rates"] == [30.0, 25.0]
    assert profile_defaults(profile)["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_launch_py_runs_a_plain_program_as_a_process_in_its_run_dir(tmp_path: Path):
    spec = load_profile("sim", WORKSPACE).node("piper_sim").with_run_dir(tmp_path)
    kwargs = process_action_arguments(spec)
    assert kwargs["cmd"][0].endswith("piper-sim")
    assert kwargs["cmd"][1:] == ["--slcan", f"{tmp_path}/piper", "--enabled"]
    assert "--ros-args" not in kwargs["cmd"]


def test_workspace_found_from_a_subfolder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.delenv("AUDIO_VLA_WORKSPACE", raising=False)
    assert find_workspace(REPO / "src" / "audio_vla_core") == WORKSPACE


def test_run_dir_placeholder(workspace: Path, tmp_path: Path):
    name = write(
        workspace,
        "sim",
        """\
        nodes:
          - name: gen
            package: audio_vla_core
            executable: signal_generator_node
            args: [--slcan, "{run_dir}/piper"]
            params: gen.yaml
            parameters: {topic: "{run_dir}/x"}
        """,
    )
    spec = load_profile(name, workspace).nodes[0].with_run_dir(tmp_path)
    assert spec.args == ("--slcan", f"{tmp_path}/piper")
    assert spec.parameters["topic"] == f"{tmp_path}/x"


def test_project_placeholder_is_the_folder_holding_the_workspace(workspace: Path):
    name = write(
        workspace,
        "ship",
        """\
        nodes:
          - name: gen
            package: audio_vla_core
            executable: signal_generator_node
            args: ["{project}/checkpoints"]
            params: gen.yaml
            parameters: {topic: "{project}/x", frame_id: "{run_dir}"}
        """,
    )
    spec = load_profile(name, workspace).nodes[0]
    assert spec.args == (f"{workspace.resolve().parent}/checkpoints",)
    assert spec.parameters["topic"] == f"{workspace.resolve().parent}/x"
    assert spec.parameters["frame_id"] == "{run_dir}"  # filled in at start, per run


def test_stop_last_defaults_to_plain_programs_and_must_be_a_bool(workspace: Path):
    name = write(
        workspace,
        "order",
        """\
        nodes:
          - {name: device, package: p, executable: e, ros: false}
          - {name: node, package: p, executable: e}
          - {name: simulator, package: p, executable: e, stop_last: true}
        """,
    )
    assert [n.stop_last for n in load_profile(name, workspace).nodes] == [True, False, True]
    bad = write(workspace, "bad",
                "nodes:\n  - {name: n, package: p, executable: e, stop_last: 1}\n")
    with pytest.raises(ConfigError, match="'stop_last' must be true or false"):
        load_profile(bad, workspace)
