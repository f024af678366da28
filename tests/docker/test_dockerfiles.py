"""The images install the project as `make setup` does: from requirements/*.txt through
tools/setup.sh, on the official ros:jazzy base, and start only commands that exist."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from deploy_files import (
    DOCKERFILES,
    IMAGE_ROOT,
    REPO,
    REQUIREMENTS,
    arg_defaults,
    base_images,
    cli_subcommands,
    console_scripts,
    instructions,
    parse_dockerfile,
    pip_installs,
    requirement_files,
    run_scripts,
)

KINDS = sorted(DOCKERFILES)
SETUP_SH = REPO / "tools" / "setup.sh"


@pytest.fixture(params=KINDS)
def kind(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture
def path(kind: str) -> Path:
    return DOCKERFILES[kind]


def test_base_image_is_official_ros_jazzy(path):
    images = base_images(path)
    assert images, f"{path.name}: no FROM"
    for image in images:
        name, _, tag = image.partition(":")
        assert name == "ros" and tag.startswith("jazzy"), f"{path.name}: FROM {image}"


def test_no_install_step_pins_a_version_of_its_own(path):
    """Versions come only from requirements/*.txt: no `pkg==1.2` and no bare package name on a
    pip command line, and no `==` anywhere in a RUN."""
    scripts = run_scripts(path)
    installs = [pip for script in scripts for pip in pip_installs(script)]
    assert installs, f"{path.name}: no pip install found (is the parser still right?)"
    for pip in installs:
        assert not pip.packages, f"{path.name}: pip installs {pip.packages} by name"
        assert pip.requirement_files, f"{path.name}: pip install without -r: {pip.words}"
        for req in pip.requirement_files:
            assert req.startswith("requirements/"), f"{path.name}: -r {req}"
            assert (REPO / req).is_file(), f"{path.name}: -r {req} does not exist"
    for script in scripts:
        assert "==" not in script, f"{path.name}: a version pinned in a RUN: {script[:120]}"


def test_prewarm_installs_exactly_the_files_setup_sh_installs(path):
    """The cached package layer runs setup.sh's pip command on setup.sh's files: every
    requirements/*.txt except apt.txt. A new requirements file must be added there too."""
    setup_text = SETUP_SH.read_text()
    assert '"$ROOT"/requirements/*.txt' in setup_text and "*/apt.txt" in setup_text, (
        "tools/setup.sh no longer installs requirements/*.txt except apt.txt; "
        "update the Dockerfiles' package layer to match"
    )
    venv_installs = [
        pip
        for script in run_scripts(path)
        for pip in pip_installs(script)
        if ".venv/bin/python" in pip.words
    ]
    assert len(venv_installs) == 1, f"{path.name}: expected one pip install into .venv"
    assert set(venv_installs[0].requirement_files) == requirement_files()


def test_uv_for_python_comes_from_the_requirement_files(path):
    """The one tool installed before the venv (uv, which installs CPython 3.11) is installed
    from requirements/build.txt, so its version is pinned there, not in the Dockerfile."""
    bootstrap = [
        pip
        for script in run_scripts(path)
        for pip in pip_installs(script)
        if "/opt/uv-bootstrap/bin/pip" in pip.words
    ]
    assert [p.requirement_files for p in bootstrap] == [["requirements/build.txt"]]
    pins = (REQUIREMENTS / "build.txt").read_text()
    assert re.search(r"^uv==\d+(\.\d+)+\s*$", pins, re.M), (
        "requirements/build.txt must pin uv (uv==X.Y.Z): the images install Python 3.11 with it"
    )


def test_python_version_is_the_one_setup_sh_uses(path):
    """setup.sh's default interpreter (python3.11), the images' PYTHON_VERSION and the
    interpreter of this venv agree: the cp311 ROS wheels are the ones tested here."""
    default = re.search(r"PY=\$\{PYTHON:-python(\d+\.\d+)\}", SETUP_SH.read_text())
    assert default, "tools/setup.sh: no PY=${PYTHON:-pythonX.Y} default"
    here = f"{sys.version_info.major}.{sys.version_info.minor}"
    assert arg_defaults(path)["PYTHON_VERSION"] == default.group(1) == here
    scripts = "\n".join(run_scripts(path))
    assert f"/usr/local/bin/python{here}" in scripts, "python3.11 not put on PATH for setup.sh"


def test_debian_packages_come_from_apt_txt(path):
    apt = [s for s in run_scripts(path) if "apt-get install" in s]
    assert len(apt) == 1, f"{path.name}: expected one apt-get install"
    script = apt[0]
    assert "requirements/apt.txt" in script
    assert "--no-install-recommends" in script
    for tool in ("cmake", "g++", "make", "python3-venv"):  # setup.sh's interface build, uv
        assert re.search(rf"(^|\s){re.escape(tool)}([\s;]|$)", script), f"{path.name}: no {tool}"
    copies = [c.value for c in instructions(path, "COPY")]
    assert ("requirements/apt.txt", "requirements/apt.txt") in copies


def test_project_is_installed_by_setup_sh_after_copying_the_tree(path):
    commands = parse_dockerfile(path)
    copy_all = next(
        i for i, c in enumerate(commands) if c.cmd == "COPY" and c.value == (".", ".")
    )
    setup = [
        i for i, c in enumerate(commands) if c.cmd == "RUN" and "bash tools/setup.sh" in c.value[0]
    ]
    assert len(setup) == 1 and setup[0] > copy_all
    workdir = instructions(path, "WORKDIR")[-1].value[0]
    assert workdir == IMAGE_ROOT


def test_torch_build_is_chosen_by_index_not_by_version(kind, path):
    """torch's version is ml.txt's pin in both images; only the index (CPU wheels on the robot,
    CUDA wheels on the GPU host) differs, and both pip runs see the same index."""
    assert re.search(r"^torch==\d", (REQUIREMENTS / "ml.txt").read_text(), re.M)
    index = arg_defaults(path)["TORCH_INDEX_URL"]
    if kind == "robot":
        assert index == "https://download.pytorch.org/whl/cpu"
    else:
        assert index == "" or re.fullmatch(r"https://download\.pytorch\.org/whl/cu\d+", index)
    pip_runs = [s for s in run_scripts(path) if ".venv" in s and ("pip install" in s or
                                                                   "setup.sh" in s)]
    assert len(pip_runs) == 2
    for script in pip_runs:
        assert 'PIP_EXTRA_INDEX_URL="$TORCH_INDEX_URL"' in script


def test_gpu_image_refuses_a_cpu_torch():
    scripts = "\n".join(run_scripts(DOCKERFILES["gpu"]))
    assert "torch.version.cuda" in scripts and "sys.exit" in scripts


def test_entry_points_exist(path):
    """CMD/ENTRYPOINT name console scripts of src/*/setup.py (audio-vla: a real subcommand),
    and ros_entrypoint.sh (which sources the image's Python 3.12 ROS) is switched off."""
    scripts = console_scripts()
    (entrypoint,) = instructions(path, "ENTRYPOINT")
    assert entrypoint.json and entrypoint.value == (), f"{path.name}: ENTRYPOINT {entrypoint}"
    (cmd,) = instructions(path, "CMD")
    assert cmd.json, f"{path.name}: CMD must be exec form"
    exe, *args = cmd.value
    assert exe in scripts, f"{path.name}: CMD {exe} is not a console script"
    if exe == "audio-vla":
        assert args and args[0] in cli_subcommands()


def test_environment_points_at_the_venv_and_workspace(path):
    env = {}
    for c in instructions(path, "ENV"):
        env.update(dict(zip(c.value[::2], c.value[1::2], strict=True)))
    assert env["VIRTUAL_ENV"] == f"{IMAGE_ROOT}/.venv"
    assert env["PATH"].startswith(f"{IMAGE_ROOT}/.venv/bin:")
    assert env["AUDIO_VLA_WORKSPACE"] == f"{IMAGE_ROOT}/ros2_ws"
    assert (REPO / "ros2_ws" / "launch").is_dir()
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in env, "chosen by compose, not baked in"


def test_dockerignore_keeps_what_setup_sh_needs_and_drops_host_builds():
    entries = {
        line.strip()
        for line in (REPO / ".dockerignore").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    }
    for needed in ("requirements", "tools", "src", "ros2_ws", "pyproject.toml"):
        assert needed not in entries and f"{needed}/" not in entries
        assert (REPO / needed).exists()
    for dropped in (".venv", "build", "bags", "**/*.egg-info", "**/__pycache__", ".git"):
        assert dropped in entries, f".dockerignore must exclude {dropped}"
    assert not any(e.startswith("!") for e in entries)


def test_dockerfiles_pass_hadolint(path):
    hadolint = Path(sys.executable).parent / "hadolint"
    result = subprocess.run(
        [str(hadolint), "--no-color", "--failure-threshold", "info", str(path)],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert result.returncode == 0, result.stdout + result.stderr
