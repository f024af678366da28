"""Reading the deployment files (docker/, ros2_ws/) and what they must agree with in the tree.

Everything is read from source (setup.py, cli/main.py, YAML, Dockerfiles), never by importing
the packages, so these checks see exactly what an image build would copy.
"""

from __future__ import annotations

import ast
import os
import re
import shlex
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import dockerfile
import yaml

REPO = Path(__file__).resolve().parents[2]
DOCKER = REPO / "docker"
DOCKERFILES = {"robot": DOCKER / "robot.Dockerfile", "gpu": DOCKER / "gpu.Dockerfile"}
COMPOSE_FILE = DOCKER / "compose.yaml"
EXAMPLE_ENV = DOCKER / "example.env"
REQUIREMENTS = REPO / "requirements"
LAUNCH = REPO / "ros2_ws" / "launch"
# Where the images put the repository (WORKDIR of both Dockerfiles).
IMAGE_ROOT = "/opt/audio-vla"


# --- the source tree ------------------------------------------------------------------------


def console_scripts() -> dict[str, str]:
    """``name -> module:function`` of every console script in src/*/setup.py."""
    scripts: dict[str, str] = {}
    for setup_py in sorted(REPO.glob("src/*/setup.py")):
        for node in ast.walk(ast.parse(setup_py.read_text())):
            if isinstance(node, ast.keyword) and node.arg == "entry_points":
                entry_points = ast.literal_eval(node.value)
                for line in entry_points.get("console_scripts", []):
                    name, target = (part.strip() for part in line.split("=", 1))
                    scripts[name] = target
    return scripts


def module_file(target: str) -> Path | None:
    """The source file of ``package.module:function``, looked up under src/*/."""
    module = target.split(":", 1)[0]
    relative = Path(*module.split("."))
    for candidate in (relative.with_suffix(".py"), relative / "__init__.py"):
        found = sorted(REPO.glob(f"src/*/{candidate}"))
        if found:
            return found[0]
    return None


def defines(path: Path, name: str) -> bool:
    """Whether a module binds ``name`` at top level (def, class or assignment)."""
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name == name:
            return True
        if isinstance(node, ast.Assign):
            if any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
                return True
    return False


def cli_subcommands() -> dict[str, str]:
    """``audio-vla`` subcommand -> module under audio_vla_core.cli (the COMMANDS table)."""
    main_py = REPO / "src/audio_vla_core/audio_vla_core/cli/main.py"
    for node in ast.parse(main_py.read_text()).body:
        target = getattr(node, "target", None) or (getattr(node, "targets", None) or [None])[0]
        if isinstance(target, ast.Name) and target.id == "COMMANDS":
            table = ast.literal_eval(node.value)
            return {name: module for name, (module, _help) in table.items()}
    raise AssertionError(f"{main_py}: no COMMANDS table")


def launch_profiles() -> set[str]:
    return {p.stem for p in LAUNCH.glob("*.yaml")}


def repo_path(image_path: str) -> Path:
    """The file in this tree that the images have at ``image_path`` (under /opt/audio-vla)."""
    assert image_path.startswith(IMAGE_ROOT + "/"), f"{image_path} is not under {IMAGE_ROOT}"
    return REPO / image_path[len(IMAGE_ROOT) + 1 :]


def requirement_files() -> set[str]:
    """The pip requirement files, as repository-relative paths (apt.txt is Debian's)."""
    return {
        f"requirements/{p.name}" for p in REQUIREMENTS.glob("*.txt") if p.name != "apt.txt"
    }


# --- Dockerfiles ----------------------------------------------------------------------------


def parse_dockerfile(path: Path) -> tuple[dockerfile.Command, ...]:
    """The instructions, as BuildKit's own parser reads them."""
    return dockerfile.parse_file(str(path))


def instructions(path: Path, cmd: str) -> list[dockerfile.Command]:
    return [c for c in parse_dockerfile(path) if c.cmd == cmd.upper()]


def arg_defaults(path: Path) -> dict[str, str]:
    """``ARG NAME=default`` values (the last one wins, as in a build)."""
    defaults: dict[str, str] = {}
    for c in instructions(path, "ARG"):
        for item in c.value:
            name, _, value = item.partition("=")
            defaults[name] = value.strip("\"'")
    return defaults


def base_images(path: Path) -> list[str]:
    """Every FROM image with ``${ARG}`` references resolved to the ARG defaults."""
    defaults = arg_defaults(path)
    images = []
    for c in instructions(path, "FROM"):
        image = re.sub(r"\$\{?(\w+)\}?", lambda m: defaults.get(m.group(1), m.group(0)), c.value[0])
        images.append(image)
    return images


def run_scripts(path: Path) -> list[str]:
    """The shell text of every RUN instruction."""
    return [" ".join(c.value) for c in instructions(path, "RUN")]


def simple_commands(script: str) -> Iterator[list[str]]:
    """The words of each simple command in a shell script (split at ; && || | and newlines)."""
    lexer = shlex.shlex(script, posix=True, punctuation_chars=";&|")
    lexer.whitespace_split = True
    words: list[str] = []
    for token in lexer:
        if token and set(token) <= set(";&|"):
            if words:
                yield words
            words = []
        else:
            words.append(token)
    if words:
        yield words


@dataclass(frozen=True)
class PipInstall:
    words: list[str]
    requirement_files: list[str]
    packages: list[str]  # anything named on the command line itself


_PIP_OPTIONS_WITH_VALUE = {"-i", "--index-url", "--extra-index-url", "-f", "--find-links",
                           "-t", "--target", "--prefix", "--root", "--python"}


def pip_installs(script: str) -> list[PipInstall]:
    """Every ``pip install`` (also ``python -m pip``, ``uv pip``) in a shell script."""
    found = []
    for words in simple_commands(script):
        for i in range(len(words) - 1):
            if Path(words[i]).name.startswith("pip") and words[i + 1] == "install":
                found.append(_pip_arguments(words, words[i + 2 :]))
                break
    return found


def _pip_arguments(words: list[str], args: list[str]) -> PipInstall:
    files, packages = [], []
    it = iter(args)
    for arg in it:
        if arg in ("-r", "--requirement", "-c", "--constraint"):
            files.append(next(it, ""))
        elif arg.startswith(("--requirement=", "--constraint=")):
            files.append(arg.split("=", 1)[1])
        elif arg in _PIP_OPTIONS_WITH_VALUE:
            next(it, None)
        elif not arg.startswith("-"):
            packages.append(arg)
    return PipInstall(words, files, packages)


# --- compose --------------------------------------------------------------------------------


def load_compose() -> dict:
    return yaml.safe_load(COMPOSE_FILE.read_text())


def read_env_file(path: Path) -> dict[str, str]:
    env = {}
    for line in path.read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            name, _, value = line.partition("=")
            env[name.strip()] = value.strip()
    return env


_VARIABLE = re.compile(r"\$\{(?P<name>\w+)(?P<op>:?[-?])?(?P<arg>[^}]*)\}|\$\$")


def variables(text: str) -> set[str]:
    """The names of every ``${VAR...}`` reference in compose-file text."""
    return {m.group("name") for m in _VARIABLE.finditer(text) if m.group("name")}


def interpolate(value: object, env: Mapping[str, str]) -> object:
    """Compose's variable interpolation (``${VAR}``, ``${VAR:-d}``, ``${VAR-d}``, ``${VAR:?e}``,
    ``${VAR?e}``, ``$$``) applied to every string of a loaded compose document."""
    if isinstance(value, dict):
        return {k: interpolate(v, env) for k, v in value.items()}
    if isinstance(value, list):
        return [interpolate(v, env) for v in value]
    if not isinstance(value, str):
        return value

    def substitute(m: re.Match[str]) -> str:
        if m.group(0) == "$$":
            return "$"
        name, op, arg = m.group("name"), m.group("op") or "", m.group("arg")
        current = env.get(name)
        unset_or_empty = current is None or (op.startswith(":") and current == "")
        if op.endswith("-"):
            return arg if unset_or_empty else current
        if op.endswith("?"):
            if unset_or_empty:
                raise KeyError(f"required variable {name} is missing: {arg}")
            return current
        return current or ""

    return _VARIABLE.sub(substitute, value)


def compose_source(source: str) -> Path:
    """A bind-mount source of compose.yaml, resolved as compose does (relative to docker/)."""
    return Path(os.path.normpath(DOCKER / source))
