"""Launch profiles: parsing, schema checks against params files, overrides, errors with lines."""

from __future__ import annotations

import re
import tempfile
import textwrap
from pathlib import Path

import pytest

from audio_vla_core.cli.main import main
from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.executables import resolve_executable
from audio_vla_core.launch.profile import NodeSpec, find_workspace, load_profile
from audio_vla_core.launch.ros_launch import (
    node_action_arguments,
    process_action_arguments,
    profile_defaults,
)
from audio_vla_core.launch.supervisor import Supervisor, node_environment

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
        "rates": [4.0, 5.5],
        "nested.gain": 3,
    }
    assert isinstance(spec.parameters["fps"], float)
    assert all(isinstance(r, float) for r in spec.parameters["rates"])  # one ROS array type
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
        ("=x", r"--set '=x': expected NODE.PARAM=VALUE"),
        (".fps=1", r"expected NODE.PARAM=VALUE"),
        ("gen.fps=", r"parameter 'fps' must be a number \(like 15.0\), got ''"),
        ("gen..p=1", r"node 'gen' has no parameter '.p'; known: enabled"),
        ("gen.fps=.inf", r"--set 'gen.fps=.inf': parameter 'fps' must be finite, got inf"),
        ("gen.rates=[1, .nan]", r"parameter 'rates' must be finite, got \[1, nan\]"),
        ("gen.width=~", r"parameter 'width' must be an integer \(like 640\), got None"),
        ("gen.fps=1" + "0" * 400, r"integer 10{19}\.\.\. \(401 characters\) is out of the 64-bit"),
        ("gen.width=1" + "0" * 5000, r"\(5001 characters\) is out of the 64-bit range"),
        ("gen.width=9223372036854775808", r"integer 9223372036854775808 is out of the 64-bit"),
        ("gen.fps=" + "[" * 10_000, r"--set 'gen.fps=\[\[.*': nested deeper than 50 levels"),
        ("gen.topic=!!timestamp x", r"cannot read 'x' as tag:yaml.org,2002:timestamp"),
        ("gen.topic=*a", r"invalid YAML: found undefined alias 'a'"),
        ("gen.topic=\udcff", r"invalid YAML: character #xdcff is not allowed"),
        ("gen.topic={a: b}", r"parameter 'topic' must be a string \(like 'image_raw'\)"),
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


def _node(extra: str) -> str:
    return f"nodes:\n  - {{name: gen, package: p, executable: e{extra}}}\n"


BOMB = "".join(  # 9**7 strings once expanded, a few hundred bytes of text
    f"{k}: &{k} [{', '.join([f'*{p}'] * 9)}]\n" for p, k in zip("abcdef", "bcdefg", strict=True)
)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("nodes: " + "[" * 10_000, r"^\S+basic.yaml:1: nested deeper than 50 levels$"),
        ("a:\n" + "".join(" " * i + "b:\n" for i in range(1, 60)), r"basic.yaml:50: nested deeper"),
        ("? [a, b]\n: 1\n", r"basic.yaml:1: a mapping key must be a string, got \['a', 'b'\]"),
        ("nodes:\n  - {[1]: 2}\n", r"basic.yaml:2: a mapping key must be a string, got \[1\]"),
        ("on: 1\n", r"basic.yaml:1: a mapping key must be a string, got True \(quote it\)"),
        ("a: &a [x, x, x, x, x, x, x, x, x]\n" + BOMB, r"basic.yaml:\d: aliases expand to more"),
        ("nodes: &a [*a]\n", r"basic.yaml:1: an alias refers to the collection it is in"),
        (
            "a0: &a0 [x]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n" for i in range(1, 60)),
            r"basic.yaml:50: aliases nest deeper than 50 levels",
        ),
        ("description: a\ndescription: b\n", r"basic.yaml:2: duplicate key 'description' \(first"),
        ("- a\n", r"basic.yaml: a profile is a mapping .*; this is a list, not a mapping"),
        ("just text\n", r"basic.yaml: a profile is a mapping .*; this is a string, not a mapping"),
        ("", r"basic.yaml: a profile is a mapping with a 'nodes' list; this is empty"),
        ("a: 1\n---\nb: 2\n", r"basic.yaml:2: invalid YAML: but found another document"),
        ("description: 2020-13-45\n", r"basic.yaml:1: cannot read '2020-13-45' as .*timestamp"),
        ("description: !!int x\n", r"basic.yaml:1: cannot read 'x' as tag:yaml.org,2002:int"),
        ('description: "a\\0b"\n', r"basic.yaml:1: a string contains a NUL character"),
        ('description: "\\ud800"\n', r"basic.yaml:1: a string contains an unpaired surrogate"),
        ("description: [a]\n" + _node(""), r"basic.yaml:1: 'description' must be a string"),
        ("nodes: [gen]\n", r"basic.yaml:1: every entry of 'nodes' must be a mapping, got 'gen'"),
        ("requires: [1]\n" + _node(""), r"basic.yaml:1: 'requires' must be a list of strings"),
        (_node(", params: gen.yaml, parameters: {fps: .inf}"), r"basic.yaml:2: node 'gen': "
         r"parameter 'fps' must be finite, got inf"),
        (_node(", params: gen.yaml, parameters: {width: 1" + "0" * 400 + "}"),
         r"basic.yaml:2: integer 10{19}\.\.\. \(401 characters\) is out of the 64-bit range"),
        (_node(", parameters: {x: ~}"), r"basic.yaml:2: node 'gen': parameter 'x' must be a bool, "
         r"an integer, a finite number, a string or a list of one of those, got None"),
        (_node(", parameters: {x: [[1]]}"), r"parameter 'x' must be a bool, .* got \[\[1\]\]"),
        (_node(", parameters: {x: [1, a]}"), r"parameter 'x' must be a bool, .* got \[1, 'a'\]"),
        (_node(", parameters: {a.b: 1, a: {b: 2}}"), r"basic.yaml:2: node 'gen': parameter 'a.b' "
         r"is given twice"),
        (_node(", parameters: {'a b': 1}"), r"parameter name 'a b' is not a valid ROS parameter"),
        (_node(", parameters: [fps]"), r"basic.yaml:2: 'parameters' must be a mapping of PARAM"),
        (_node(", respawn: 'yes'"), r"basic.yaml:2: 'respawn' must be true or false, got 'yes'"),
        (_node(", respawn_delay: -1"), r"'respawn_delay' must be a number of seconds >= 0, got -1"),
        (_node(", respawn_delay: .nan"), r"'respawn_delay' must be a number of seconds >= 0"),
        (_node(", max_respawns: .inf"), r"'max_respawns' must be an integer >= 0, got inf"),
        (_node(", max_respawns: 2.5"), r"'max_respawns' must be an integer >= 0, got 2.5"),
        (_node(", log_level: 3"), r"'log_level' must be one of debug, info, warn, error, fatal"),
        (_node(", args: [--x, true]"), r"'args' must be a list of strings or numbers, got"),
        (_node(", namespace: 5"), r"basic.yaml:2: 'namespace' must be a string, got 5"),
        (_node(", namespace: 1x"), r"namespace '/1x' is not a valid ROS namespace"),
        (_node(", namespace: /a//b"), r"namespace '/a//b' is not a valid ROS namespace"),
        (_node(", remappings: {audio: 5}"), r"remapping 'audio': 5 must map a ROS name to a ROS"),
        (_node(", remappings: {'a b': c}"), r"remapping 'a b': 'c' must map a ROS name"),
        (_node(", environment: {A: true}"), r"basic.yaml:2: environment value of 'A' must be a "
         r"string or a number, got True"),
        (_node(", environment: {A: [1]}"), r"environment value of 'A' must be .*, got \[1\]"),
        (_node(", environment: {'A=B': 1}"), r"environment name 'A=B' is not a valid variable"),
        ("environment: [A]\n" + _node(""), r"basic.yaml:1: 'environment' must be a mapping"),
        (_node(", params: 5"), r"basic.yaml:2: 'params' must be a file name, got 5"),
        (_node(", params: ."), r"basic.yaml:2: params file \S+params is not a file"),
        (_node(", params: " + "x" * 300), r"basic.yaml:2: params file '\S+': File name too long"),
        ("nodes:\n  - {name: a, package: a b, executable: e}\n", r"package name 'a b' is not a"),
        ('nodes:\n  - {name: "gen\\n", package: p, executable: e}\n', r"node name 'gen\\n' is not"),
        (_node(', parameters: {"a\\n": 1}'), r"parameter name 'a\\n' is not a valid ROS parameter"),
        ("nodes:\n  - {name: a" + "b" * 200 + ", package: p, executable: e}\n",
         r"node name 'abbb.*' is not a valid ROS name \(.*at most 200\)"),
    ],
)
def test_hostile_profiles_are_one_line_naming_file_and_line(
    workspace: Path, text: str, message: str
):
    (workspace / "launch" / "basic.yaml").write_text(text)
    with pytest.raises(ConfigError, match=message) as raised:
        load_profile("basic", workspace)
    assert "\n" not in str(raised.value) and len(str(raised.value)) < 400


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"description: ok\nnodes: \xff\xfe\n", r"basic.yaml:2: not UTF-8 text \(byte 0xff\)"),
        (b"description: x\nnodes:\n  - a\x00\n", r"basic.yaml:3: invalid YAML: character #x0000"),
        (b"a: " + b"x" * (1 << 20), r"basic.yaml: larger than 1 MiB; not a launch file"),
    ],
)
def test_unreadable_bytes_name_the_line(workspace: Path, data: bytes, message: str):
    (workspace / "launch" / "basic.yaml").write_bytes(data)
    with pytest.raises(ConfigError, match=message):
        load_profile("basic", workspace)


def test_aliases_and_merge_keys_still_work(workspace: Path):
    name = write(
        workspace,
        "merge",
        """\
        nodes:
          - &base {name: a, package: p, executable: e, respawn: true, args: [--x]}
          - {<<: *base, name: b, respawn: false}
        """,
    )
    a, b = load_profile(name, workspace).nodes
    assert (a.name, a.respawn, b.name, b.respawn, b.args) == ("a", True, "b", False, ("--x",))


def test_escaped_surrogate_pair_is_one_character(workspace: Path):
    write(workspace, "emoji", 'description: "\\ud83d\\ude00"\n' + _node(""))
    assert load_profile("emoji", workspace).description == "\U0001f600"


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("x" * 300, r"profile '\S+\.\.\.x+\.yaml': File name too long"),
        ("folder", r"profile file \S+folder.yaml is not a file"),
        ("/nonexistent/p.yaml", r"profile file /nonexistent/p.yaml does not exist"),
    ],
)
def test_profile_names_that_are_no_file(workspace: Path, name: str, message: str):
    (workspace / "launch" / "folder.yaml").mkdir()
    with pytest.raises(ConfigError, match=message):
        load_profile(name, workspace)


@pytest.mark.parametrize(
    ("text", "args", "message"),
    [
        ("nodes: " + "[" * 10_000, [], r"basic.yaml:1: nested deeper than 50 levels"),
        (BASIC, ["--set", "gen.fps=.inf"], r"parameter 'fps' must be finite, got inf"),
        (BASIC, ["--set", "gen.width=1" + "0" * 400], r"is out of the 64-bit range"),
        (BASIC, ["--duration", "nan"], r"--duration must be a finite number of .* got nan"),
        (BASIC, ["--duration", "-1"], r"--duration must be a finite number of .* got -1"),
    ],
)
def test_up_reports_a_bad_profile_in_one_line_and_exits_2(
    workspace: Path, capsys: pytest.CaptureFixture[str], text: str, args: list[str], message: str
):
    write(workspace, "basic", text)
    assert main(["up", "basic", "--workspace", str(workspace), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("audio-vla up: error: ") and err.count("\n") == 1
    assert re.search(message, err), err


def test_run_folder_of_a_profile_with_the_longest_file_name(
    workspace: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    name = write(workspace, "p" * 250, BASIC)
    Supervisor(load_profile(name, workspace))
    assert [p.name for p in tmp_path.glob("audio-vla-*/gen.params.yaml")] == ["gen.params.yaml"]


def test_unknown_profile_lists_available(workspace: Path):
    write(workspace, "basic", BASIC)
    with pytest.raises(ConfigError, match=r"unknown profile 'robto'; available: basic"):
        load_profile("robto", workspace)


def test_long_executable_name_is_not_installed():
    spec = NodeSpec(name="cam", package="p", executable="x" * 300)
    with pytest.raises(ConfigError, match=r"node 'cam': executable 'x+' of package 'p' is not"):
        resolve_executable(spec)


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
