"""Launch profiles: which nodes a run starts, with which parameters and environment.

A profile is YAML in ``ros2_ws/launch/``; each node entry names an installed executable and a
params file (the node's parameter schema: every parameter with its default and type). Inline
``parameters`` and ``--set NODE.PARAM=VALUE`` overrides are checked against that schema here,
before anything starts, so a typo or wrong type is one line naming the file, line or key.
The same parsed profile drives both `audio-vla up` and the ROS 2 ``*.launch.py`` files.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.yaml_lines import LineDict, load_yaml

# Hardware and services a profile may require; `audio-vla doctor` checks each.
REQUIREMENTS = ("can", "audio", "camera", "gpu")
_PROFILE_KEYS = {"description", "requires", "environment", "nodes"}
_NODE_KEYS = {
    "name",
    "package",
    "executable",
    "namespace",
    "params",
    "parameters",
    "remappings",
    "args",
    "respawn",
    "respawn_delay",
    "max_respawns",
    "environment",
    "log_level",
    "ros",
    "stop_last",
}
_LOG_LEVELS = ("debug", "info", "warn", "error", "fatal")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
RUN_DIR = "{run_dir}"
PROJECT = "{project}"  # the folder holding ros2_ws/ (shipped checkpoints, sample bags)


@dataclass(frozen=True)
class NodeSpec:
    name: str
    package: str
    executable: str
    namespace: str = "/"
    parameters: Mapping[str, Any] = field(default_factory=dict)
    params_file: Path | None = None
    remappings: Mapping[str, str] = field(default_factory=dict)
    args: tuple[str, ...] = ()
    respawn: bool = False
    respawn_delay: float = 1.0
    max_respawns: int = 10
    environment: Mapping[str, str] = field(default_factory=dict)
    log_level: str = "info"
    # False for a plain program (a simulator on a pty): it gets no --ros-args.
    ros: bool = True
    # Stopped after the other nodes, as a device must outlive its driver (default: plain
    # programs); a simulator that is also a ROS node sets it.
    stop_last: bool = False

    def command_args(self, params_file: Path) -> list[str]:
        """Everything after the executable."""
        return [*self.args, *(self.ros_args(params_file) if self.ros else [])]

    def ros_args(self, params_file: Path) -> list[str]:
        """The ``--ros-args`` section: node name, namespace, parameters, remappings, log level."""
        out = [
            "--ros-args",
            "-r",
            f"__node:={self.name}",
            "-r",
            f"__ns:={self.namespace}",
            "--params-file",
            str(params_file),
            "--log-level",
            self.log_level,
        ]
        for src, dst in self.remappings.items():
            out += ["-r", f"{src}:={dst}"]
        return out

    def params_document(self) -> dict[str, Any]:
        """The node's complete parameters as a ROS params-file document."""
        return {"/**": {"ros__parameters": dict(self.parameters)}}

    def with_run_dir(self, run_dir: Path) -> NodeSpec:
        """``{run_dir}`` -> this run's private folder, so nodes of one run can share files (a
        simulator's device link) without meeting another run's."""
        return self.substituted(RUN_DIR, str(run_dir))

    def substituted(self, placeholder: str, value: str) -> NodeSpec:
        """``placeholder`` replaced by ``value`` in arguments and string parameters."""

        def sub(item: Any) -> Any:
            if isinstance(item, str):
                return item.replace(placeholder, value)
            if isinstance(item, list):
                return [sub(v) for v in item]
            return item

        return replace(
            self,
            args=tuple(sub(a) for a in self.args),
            parameters={k: sub(v) for k, v in self.parameters.items()},
        )


@dataclass(frozen=True)
class Profile:
    name: str
    path: Path
    description: str
    requires: tuple[str, ...]
    environment: Mapping[str, str]
    nodes: tuple[NodeSpec, ...]

    def node(self, name: str) -> NodeSpec:
        for spec in self.nodes:
            if spec.name == name:
                return spec
        raise ConfigError(
            f"profile '{self.name}' has no node '{name}'; nodes: {', '.join(self.node_names)}"
        )

    @property
    def node_names(self) -> list[str]:
        return [n.name for n in self.nodes]


def find_workspace(start: Path | None = None) -> Path:
    """The ``ros2_ws`` folder: $AUDIO_VLA_WORKSPACE, else the nearest one above ``start``
    (the current directory), else the one beside this source tree."""
    env = os.environ.get("AUDIO_VLA_WORKSPACE")
    if env:
        return Path(env).resolve()
    here = (start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "ros2_ws" / "launch").is_dir():
            return folder / "ros2_ws"
    source_tree = Path(__file__).resolve().parents[4] / "ros2_ws"
    if source_tree.is_dir():
        return source_tree
    raise ConfigError(
        "no ros2_ws/ workspace found; run from the project or set AUDIO_VLA_WORKSPACE"
    )


def available_profiles(workspace: Path) -> list[str]:
    return sorted(p.stem for p in (workspace / "launch").glob("*.yaml"))


def profile_path(name_or_path: str, workspace: Path) -> Path:
    if name_or_path.endswith((".yaml", ".yml")) or os.sep in name_or_path:
        path = Path(name_or_path)
        if not path.is_file():
            raise ConfigError(f"profile file {path} does not exist")
        return path
    path = workspace / "launch" / f"{name_or_path}.yaml"
    if not path.is_file():
        known = ", ".join(available_profiles(workspace)) or "none"
        raise ConfigError(
            f"unknown profile '{name_or_path}'; available: {known} (in {path.parent})"
        )
    return path


def load_profile(
    name_or_path: str, workspace: Path | None = None, overrides: Sequence[str] = ()
) -> Profile:
    """Parse and validate a profile, merge its parameters and apply ``--set`` overrides."""
    workspace = workspace or find_workspace()
    path = profile_path(name_or_path, workspace)
    doc = load_yaml(path)
    if not isinstance(doc, LineDict):
        raise ConfigError(f"{path}: a profile is a mapping with a 'nodes' list")
    _check_keys(doc, _PROFILE_KEYS, path, "profile")
    nodes_doc = doc.get("nodes")
    if not isinstance(nodes_doc, list) or not nodes_doc:
        raise ConfigError(f"{path}:{doc.line_of('nodes')}: 'nodes' must be a non-empty list")
    requires = _string_list(
        doc.get("requires", []), f"{path}:{doc.line_of('requires')}: 'requires'"
    )
    for req in requires:
        if req not in REQUIREMENTS:
            raise ConfigError(
                f"{path}:{doc.line_of('requires')}: unknown requirement '{req}'; "
                f"known: {', '.join(REQUIREMENTS)}"
            )
    project = str(workspace.resolve().parent)
    nodes = [_node(n, path, workspace).substituted(PROJECT, project) for n in nodes_doc]
    names = [n.name for n in nodes]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ConfigError(f"{path}: node name(s) used twice: {', '.join(duplicates)}")
    profile = Profile(
        name=path.stem,
        path=path,
        description=str(doc.get("description", "")),
        requires=tuple(requires),
        environment=_environment(
            doc.get("environment", {}), f"{path}:{doc.line_of('environment')}"
        ),
        nodes=tuple(nodes),
    )
    return apply_overrides(profile, overrides)


def _check_keys(doc: LineDict, known: Iterable[str], path: Path, what: str) -> None:
    for key in doc:
        if key not in known:
            raise ConfigError(
                f"{path}:{doc.line_of(key)}: unknown {what} key '{key}'; "
                f"known: {', '.join(sorted(known))}"
            )


def _string_list(value: Any, where: str) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, (str, int, float)) for v in value):
        raise ConfigError(f"{where} must be a list of strings")
    return [str(v) for v in value]


def _environment(value: Any, where: str) -> dict[str, str]:
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: 'environment' must be a mapping of NAME: value")
    return {str(k): str(v) for k, v in value.items()}


def _node(doc: Any, path: Path, workspace: Path) -> NodeSpec:
    if not isinstance(doc, LineDict):
        raise ConfigError(f"{path}: every entry of 'nodes' must be a mapping")
    at = f"{path}:{doc.line}"
    _check_keys(doc, _NODE_KEYS, path, "node")
    for key in ("name", "package", "executable"):
        if not isinstance(doc.get(key), str) or not doc[key]:
            raise ConfigError(f"{at}: node entry needs '{key}' (a string)")
    name = doc["name"]
    if not _NAME.match(name):
        raise ConfigError(
            f"{path}:{doc.line_of('name')}: node name '{name}' is not a valid ROS name"
        )
    where = f"{path}:{doc.line}: node '{name}'"

    params_file = None
    parameters: dict[str, Any] = {}
    if "params" in doc:
        params_file = _resolve(doc["params"], path, workspace)
        parameters = read_params_file(params_file)
    inline = doc.get("parameters", {})
    if not isinstance(inline, dict):
        raise ConfigError(f"{path}:{doc.line_of('parameters')}: 'parameters' must be a mapping")
    for key, value in _flatten(inline).items():
        parameters[key] = _checked(
            parameters, key, value, f"{path}:{doc.line_of('parameters')}: node '{name}'"
        )

    remappings = doc.get("remappings", {})
    if not isinstance(remappings, dict):
        raise ConfigError(
            f"{path}:{doc.line_of('remappings')}: 'remappings' must be a mapping FROM: TO"
        )
    log_level = str(doc.get("log_level", "info")).lower()
    if log_level not in _LOG_LEVELS:
        raise ConfigError(
            f"{path}:{doc.line_of('log_level')}: log_level must be one of {', '.join(_LOG_LEVELS)}"
        )
    respawn = doc.get("respawn", False)
    if not isinstance(respawn, bool):
        raise ConfigError(f"{path}:{doc.line_of('respawn')}: 'respawn' must be true or false")
    try:
        respawn_delay = float(doc.get("respawn_delay", 1.0))
        max_respawns = int(doc.get("max_respawns", 10))
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{where}: respawn_delay / max_respawns must be numbers") from e
    ros = doc.get("ros", True)
    stop_last = doc.get("stop_last", not ros)
    for key, value in (("ros", ros), ("stop_last", stop_last)):
        if not isinstance(value, bool):
            raise ConfigError(f"{path}:{doc.line_of(key)}: '{key}' must be true or false")
    if not ros and ({"params", "parameters", "remappings"} & set(doc)):
        raise ConfigError(
            f"{where}: a node with 'ros: false' takes no params, parameters or remappings"
        )
    namespace = str(doc.get("namespace", "/"))
    if not namespace.startswith("/"):
        namespace = "/" + namespace
    return NodeSpec(
        name=name,
        package=doc["package"],
        executable=doc["executable"],
        namespace=namespace,
        parameters=parameters,
        params_file=params_file,
        remappings={str(k): str(v) for k, v in remappings.items()},
        args=tuple(_string_list(doc.get("args", []), f"{path}:{doc.line_of('args')}: 'args'")),
        respawn=respawn,
        respawn_delay=respawn_delay,
        max_respawns=max_respawns,
        environment=_environment(
            doc.get("environment", {}), f"{path}:{doc.line_of('environment')}"
        ),
        log_level=log_level,
        ros=ros,
        stop_last=stop_last,
    )


def _resolve(value: Any, profile: Path, workspace: Path) -> Path:
    """A params path: absolute, or relative to ros2_ws/params/."""
    candidate = Path(str(value))
    path = candidate if candidate.is_absolute() else workspace / "params" / candidate
    if not path.is_file():
        raise ConfigError(f"{profile}: params file {path} does not exist")
    return path


def read_params_file(path: Path) -> dict[str, Any]:
    """The flattened parameters of a single-node ROS params file (``NODE: ros__parameters:``)."""
    doc = load_yaml(path)
    if not isinstance(doc, dict) or len(doc) != 1:
        raise ConfigError(
            f"{path}: a params file holds one node: 'NODE_NAME: {{ros__parameters: ...}}'"
        )
    (section,) = doc.values()
    if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
        raise ConfigError(f"{path}: missing 'ros__parameters' under the node name")
    return _flatten(section["ros__parameters"])


def _flatten(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in params.items():
        full = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{full}."))
        else:
            out[full] = value
    return out


def _type_name(value: Any) -> str:
    """'a number', 'an integer', 'a list of numbers', ... for error messages."""
    if isinstance(value, list):
        return f"a list of {_type_name(value[0]).split(' ', 1)[1]}s" if value else "a list"
    names = {bool: "a bool", int: "an integer", float: "a number", str: "a string"}
    return names.get(type(value), f"a {type(value).__name__}")


def _compatible(expected: Any, value: Any) -> bool:
    if isinstance(expected, bool) or isinstance(value, bool):
        return isinstance(expected, bool) and isinstance(value, bool)
    if isinstance(expected, float):
        return isinstance(value, (int, float))
    if isinstance(expected, list):
        return isinstance(value, list) and (
            not expected or not value or all(_compatible(expected[0], v) for v in value)
        )
    return type(value) is type(expected)


def _checked(schema: Mapping[str, Any], key: str, value: Any, where: str) -> Any:
    if key in schema and not _compatible(schema[key], value):
        raise ConfigError(
            f"{where}: parameter '{key}' must be {_type_name(schema[key])} "
            f"(like {schema[key]!r}), got {value!r}"
        )
    return float(value) if isinstance(schema.get(key), float) else value


def apply_overrides(profile: Profile, overrides: Sequence[str]) -> Profile:
    """Apply ``NODE.PARAM=VALUE`` overrides (VALUE in YAML syntax, like ``ros2 run -p``)."""
    nodes = {n.name: n for n in profile.nodes}
    for item in overrides:
        target, sep, raw = item.partition("=")
        node_name, dot, key = target.partition(".")
        if not sep or not dot or not key:
            raise ConfigError(f"--set {item!r}: expected NODE.PARAM=VALUE")
        spec = nodes.get(node_name) or profile.node(node_name)
        if key not in spec.parameters:
            known = ", ".join(sorted(spec.parameters)) or "none"
            raise ConfigError(
                f"--set {item!r}: node '{node_name}' has no parameter '{key}'; known: {known}"
            )
        try:
            value = yaml.safe_load(raw) if raw else ""
        except yaml.YAMLError as e:
            raise ConfigError(f"--set {item!r}: value is not valid YAML") from e
        value = _checked(spec.parameters, key, value, f"--set {item!r}")
        nodes[node_name] = replace(spec, parameters={**spec.parameters, key: value})
    return replace(profile, nodes=tuple(nodes[n.name] for n in profile.nodes))
