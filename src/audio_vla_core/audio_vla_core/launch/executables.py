"""Finding a node's executable the way `ros2 run` does, plus the venv's own bin/."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.profile import NodeSpec


def _prefixes() -> list[Path]:
    ament = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [*ament, Path(sys.prefix)]


def _is_executable(path: str) -> bool:
    # os.path.isfile is False (never raises) for a name the system refuses, e.g. too long.
    return os.path.isfile(path) and os.access(path, os.X_OK)


def resolve_executable(spec: NodeSpec) -> str:
    """``<prefix>/lib/<package>/<executable>`` for each ament prefix, else PATH."""
    exe = spec.executable
    if os.path.isabs(exe):
        if _is_executable(exe):
            return exe
        raise ConfigError(f"node '{spec.name}': {exe} is not an executable file")
    for prefix in _prefixes():
        candidate = str(prefix / "lib" / spec.package / exe)
        if _is_executable(candidate):
            return candidate
    found = shutil.which(
        exe, path=os.pathsep.join([str(Path(sys.prefix) / "bin"), os.environ.get("PATH", "")])
    )
    if found:
        return found
    looked = ", ".join(str(p / "lib" / spec.package) for p in _prefixes())
    raise ConfigError(
        f"node '{spec.name}': executable '{exe}' of package '{spec.package}' is not installed "
        f"(looked in {looked} and on PATH); run `make setup`"
    )
