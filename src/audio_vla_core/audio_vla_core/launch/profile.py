"""Launch profiles: which nodes a run starts, with which parameters and environment.

A profile is YAML in ``ros2_ws/launch/``; each node entry names an installed executable and a
params file (the node's parameter schema: every parameter with its default and type). Inline
``parameters`` and ``--set NODE.PARAM=VALUE`` overrides are checked against that schema here,
and every other setting for its type and range, before anything starts, so a typo or a wrong
value is one `ConfigError` line naming the file and line, or the key.
The same parsed profile drives both `audio-vla up` and the ROS 2 ``*.launch.py`` files.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.parameters import checked, flat_parameters, kind_name, read_params_file
from audio_vla_core.launch.yaml_lines import LineDict, load_yaml, parse_value, shown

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
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
# At most 200 characters: a node's params file in the run folder is named after it.
MAX_NAME = 200
_TOKEN = r"[A-Za-z_][A-Za-z0-9_]*"
_NAMESPACE = re.compile(rf"/|(/{_TOKEN})+")
_TOPIC = re.compile(rf"(~/|/)?{_TOKEN}(/{_TOKEN})*")
_ENV_NAME = re.compile(_TOKEN)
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
            f"profile '{self.name}' has no node {shown(name)}; nodes: {', '.join(self.node_names)}"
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
    return sorted(p.stem for p in (workspace / "launch").glob("*.yaml") if p.is_file())


def profile_path(name_or_path: str, workspace: Path) -> Path:
    explicit = name_or_path.endswith((".yaml", ".yml")) or os.sep in name_or_path
    path = Path(name_or_path) if explicit else workspace / "launch" / f"{name_or_path}.yaml"
    if _is_file(path, "profile"):
        return path
    if explicit or path.exists():
        raise ConfigError(f"profile file {path} {_not_a_file(path)}")
    known = ", ".join(available_profiles(workspace)) or "none"
    raise ConfigError(
        f"unknown profile {shown(name_or_path)}; available: {known} (in {path.parent})"
    )


def _is_file(path: Path, what: str) -> bool:
    """Whether ``path`` is a regular file; a name the system refuses (too long) is an error."""
    try:
        return path.is_file()
    except OSError as e:
        raise ConfigError(f"{what} {shown(str(path))}: {e.strerror}") from e


def _not_a_file(path: Path) -> str:
    return "is not a file" if path.exists() else "does not exist"


def load_profile(
    name_or_path: str, workspace: Path | None = None, overrides: Sequence[str] = ()
) -> Profile:
    """Parse and validate a profile, merge its parameters and apply ``--set`` overrides."""
    workspace = workspace or find_workspace()
    path = profile_path(name_or_path, workspace)
    doc = load_yaml(path)
    if not isinstance(doc, LineDict):
        got = "empty" if doc is None else f"{kind_name(doc)}, not a mapping"
        raise ConfigError(f"{path}: a profile is a mapping with a 'nodes' list; this is {got}")
    _check_keys(doc, _PROFILE_KEYS, path, "profile")
    nodes_doc = doc.get("nodes")
    if not isinstance(nodes_doc, list) or not nodes_doc:
        raise ConfigError(f"{path}:{doc.line_of('nodes')}: 'nodes' must be a non-empty list")
    requires = _list(doc, "requires", path, _is_str, "strings")
    for req in requires:
        if req not in REQUIREMENTS:
            raise ConfigError(
                f"{path}:{doc.line_of('requires')}: unknown requirement {shown(req)}; "
                f"known: {', '.join(REQUIREMENTS)}"
            )
    project = str(workspace.resolve().parent)
    nodes = [
        _node(n, path, doc.line_of("nodes"), workspace).substituted(PROJECT, project)
        for n in nodes_doc
    ]
    names = [n.name for n in nodes]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ConfigError(f"{path}: node name(s) used twice: {', '.join(duplicates)}")
    profile = Profile(
        name=path.stem,
        path=path,
        description=_field(doc, "description", "", _is_str, "a string", path),
        requires=tuple(requires),
        environment=_environment(doc, path),
        nodes=tuple(nodes),
    )
    return apply_overrides(profile, overrides)


def _check_keys(doc: LineDict, known: Iterable[str], path: Path, what: str) -> None:
    for key in doc:
        if key not in known:
            raise ConfigError(
                f"{path}:{doc.line_of(key)}: unknown {what} key {shown(key)}; "
                f"known: {', '.join(sorted(known))}"
            )


def _is_str(value: Any) -> bool:
    return isinstance(value, str)


def _is_bool(value: Any) -> bool:
    return isinstance(value, bool)


def _is_number(value: Any) -> bool:
    """An int or a finite float, not a bool."""
    return type(value) is int or (type(value) is float and math.isfinite(value))


def _is_text(value: Any) -> bool:
    """What an argument or environment value may be: a string or a number."""
    return isinstance(value, str) or _is_number(value)


def _field(
    doc: LineDict, key: str, default: Any, check: Callable[[Any], bool], what: str, path: Path
) -> Any:
    """``doc[key]`` (``default`` when absent), which must pass ``check``."""
    if key not in doc:
        return default
    if not check(doc[key]):
        raise ConfigError(
            f"{path}:{doc.line_of(key)}: '{key}' must be {what}, got {shown(doc[key])}"
        )
    return doc[key]


def _list(
    doc: LineDict, key: str, path: Path, check: Callable[[Any], bool], what: str
) -> list[Any]:
    return _field(
        doc, key, [], lambda v: isinstance(v, list) and all(map(check, v)), f"a list of {what}",
        path,
    )


def _mapping(doc: LineDict, key: str, path: Path, what: str) -> LineDict:
    return _field(doc, key, LineDict(), lambda v: isinstance(v, LineDict), what, path)


def _environment(doc: LineDict, path: Path) -> dict[str, str]:
    env = _mapping(doc, "environment", path, "a mapping of NAME: value")
    for name, value in env.items():
        where = f"{path}:{env.line_of(name)}: environment"
        if not _ENV_NAME.fullmatch(name):
            raise ConfigError(f"{where} name {shown(name)} is not a valid variable name")
        if not _is_text(value):
            raise ConfigError(
                f"{where} value of '{name}' must be a string or a number, got {shown(value)}"
            )
    return {name: str(value) for name, value in env.items()}


def _node(doc: Any, path: Path, nodes_line: int, workspace: Path) -> NodeSpec:
    if not isinstance(doc, LineDict):
        raise ConfigError(
            f"{path}:{nodes_line}: every entry of 'nodes' must be a mapping, got {shown(doc)}"
        )
    _check_keys(doc, _NODE_KEYS, path, "node")
    for key in ("name", "package", "executable"):
        if not isinstance(doc.get(key), str) or not doc[key]:
            raise ConfigError(f"{path}:{doc.line_of(key)}: node entry needs '{key}' (a string)")
    name = doc["name"]
    for key, what in (("name", "node name"), ("package", "package name")):
        if not _NAME.fullmatch(doc[key]) or len(doc[key]) > MAX_NAME:
            raise ConfigError(
                f"{path}:{doc.line_of(key)}: {what} {shown(doc[key])} is not a valid ROS name "
                f"(a letter, then letters, digits and _, at most {MAX_NAME})"
            )
    where = f"{path}:{doc.line}: node '{name}'"
    ros = _field(doc, "ros", True, _is_bool, "true or false", path)
    if not ros and ({"params", "parameters", "remappings"} & set(doc)):
        raise ConfigError(
            f"{where}: a node with 'ros: false' takes no params, parameters or remappings"
        )

    params_file = None
    parameters: dict[str, Any] = {}
    if "params" in doc:
        params_file = _resolve(doc, path, workspace)
        parameters = read_params_file(params_file)
    inline = _mapping(doc, "parameters", path, "a mapping of PARAM: value")
    parameters.update(flat_parameters(inline, path, parameters, f": node '{name}'"))

    remappings = _mapping(doc, "remappings", path, "a mapping FROM: TO")
    for src, dst in remappings.items():
        if not (isinstance(dst, str) and _TOPIC.fullmatch(src) and _TOPIC.fullmatch(dst)):
            raise ConfigError(
                f"{path}:{remappings.line_of(src)}: remapping {shown(src)}: {shown(dst)} "
                "must map a ROS name to a ROS name"
            )
    log_level = _field(
        doc, "log_level", "info", lambda v: _is_str(v) and v.lower() in _LOG_LEVELS,
        f"one of {', '.join(_LOG_LEVELS)}", path,
    ).lower()
    namespace = _field(doc, "namespace", "/", _is_str, "a string", path)
    namespace = namespace if namespace.startswith("/") else "/" + namespace
    if not _NAMESPACE.fullmatch(namespace):
        raise ConfigError(
            f"{path}:{doc.line_of('namespace')}: namespace {shown(namespace)} is not a valid ROS "
            "namespace (/ or /a/b: letters, digits and _, not starting with a digit)"
        )
    return NodeSpec(
        name=name,
        package=doc["package"],
        executable=doc["executable"],
        namespace=namespace,
        parameters=parameters,
        params_file=params_file,
        remappings=dict(remappings),
        args=tuple(str(a) for a in _list(doc, "args", path, _is_text, "strings or numbers")),
        respawn=_field(doc, "respawn", False, _is_bool, "true or false", path),
        respawn_delay=float(
            _field(doc, "respawn_delay", 1.0, lambda v: _is_number(v) and v >= 0,
                   "a number of seconds >= 0", path)
        ),
        max_respawns=_field(doc, "max_respawns", 10, lambda v: type(v) is int and v >= 0,
                            "an integer >= 0", path),
        environment=_environment(doc, path),
        log_level=log_level,
        ros=ros,
        stop_last=_field(doc, "stop_last", not ros, _is_bool, "true or false", path),
    )


def _resolve(doc: LineDict, profile: Path, workspace: Path) -> Path:
    """A node's params file: absolute, or relative to ros2_ws/params/."""
    value = _field(doc, "params", "", lambda v: _is_str(v) and v, "a file name", profile)
    candidate = Path(value)
    path = candidate if candidate.is_absolute() else workspace / "params" / candidate
    where = f"{profile}:{doc.line_of('params')}: params file"
    if not _is_file(path, where):
        raise ConfigError(f"{where} {path} {_not_a_file(path)}")
    return path


def apply_overrides(profile: Profile, overrides: Sequence[str]) -> Profile:
    """Apply ``NODE.PARAM=VALUE`` overrides (VALUE in YAML syntax, like ``ros2 run -p``)."""
    nodes = {n.name: n for n in profile.nodes}
    for item in overrides:
        where = f"--set {shown(item)}"
        target, sep, raw = item.partition("=")
        node_name, dot, key = target.partition(".")
        if not sep or not dot or not node_name or not key:
            raise ConfigError(f"{where}: expected NODE.PARAM=VALUE")
        spec = nodes.get(node_name) or profile.node(node_name)
        if key not in spec.parameters:
            known = ", ".join(sorted(spec.parameters)) or "none"
            raise ConfigError(
                f"{where}: node '{node_name}' has no parameter {shown(key)}; known: {known}"
            )
        value = parse_value(raw, where) if raw else ""
        value = checked(spec.parameters, key, value, where)
        nodes[node_name] = replace(spec, parameters={**spec.parameters, key: value})
    return replace(profile, nodes=tuple(nodes[n.name] for n in profile.nodes))
