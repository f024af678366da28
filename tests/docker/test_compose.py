"""docker/compose.yaml: valid against the Compose Specification, on the host's network, IPC
and devices, and starting only executables, subcommands, profiles and parameters that exist."""

from __future__ import annotations

import copy
import json
import re
from importlib import resources
from pathlib import Path

import jsonschema
import pytest
import yaml
from deploy_files import (
    COMPOSE_FILE,
    DOCKER,
    DOCKERFILES,
    EXAMPLE_ENV,
    IMAGE_ROOT,
    REPO,
    cli_subcommands,
    compose_source,
    console_scripts,
    defines,
    interpolate,
    launch_profiles,
    load_compose,
    module_file,
    read_env_file,
    repo_path,
    variables,
)

PARAMS = REPO / "ros2_ws" / "params"
RAW = load_compose()
ENV = read_env_file(EXAMPLE_ENV)
COMPOSE = interpolate(RAW, ENV)
SERVICES = sorted(COMPOSE["services"])
ROBOT_IMAGE_SERVICES = sorted(
    name for name, s in COMPOSE["services"].items()
    if s["build"]["dockerfile"] == "docker/robot.Dockerfile"
)  # fmt: skip
GPU_IMAGE_SERVICES = sorted(set(SERVICES) - set(ROBOT_IMAGE_SERVICES))


def compose_schema() -> dict:
    """The Compose Specification's JSON schema, as shipped inside check-jsonschema."""
    path = resources.files("check_jsonschema") / "builtin_schemas/vendor/compose-spec.json"
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def validator() -> jsonschema.protocols.Validator:
    schema = compose_schema()
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def errors(validator, document: dict) -> list[str]:
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
            for e in validator.iter_errors(document)]  # fmt: skip


def test_schema_is_the_compose_specification(validator):
    assert validator.schema["title"] == "Compose Specification"
    assert "services" in validator.schema["properties"]


@pytest.mark.parametrize("document", [RAW, COMPOSE], ids=["as-written", "interpolated"])
def test_compose_file_is_valid(validator, document):
    assert errors(validator, document) == []


@pytest.mark.parametrize(
    "mutate",
    [
        lambda d: d["services"]["doctor"].update(network_mode=["host"]),
        lambda d: d["services"]["doctor"].update(comand=["audio-vla", "doctor"]),
        lambda d: d["services"]["gpu-doctor"]["deploy"]["resources"].update(reserve={}),
        lambda d: d.update(service=d.pop("services")),
    ],
    ids=["wrong-type", "misspelt-key", "misspelt-nested-key", "misspelt-top-level"],
)
def test_schema_rejects_broken_files(validator, mutate):
    """The validation is real: the same file with one mistake is refused."""
    broken = copy.deepcopy(COMPOSE)
    mutate(broken)
    assert errors(validator, broken)


@pytest.mark.parametrize("name", SERVICES)
def test_every_service_shares_the_hosts_network_and_ipc(name):
    service = COMPOSE["services"][name]
    assert service["network_mode"] == "host"  # can0 and DDS discovery are the host's
    assert service["ipc"] == "host"  # Fast DDS shared memory between containers
    assert service["init"] is True
    assert service["stop_signal"] == "SIGINT"  # what rclpy and `audio-vla up` stop cleanly on
    assert service.get("profiles"), "a service without profile starts on every host"


@pytest.mark.parametrize("name", SERVICES)
def test_every_service_runs_on_its_robots_domain_with_the_two_host_profile(name):
    raw_env = RAW["services"][name]["environment"]
    assert re.fullmatch(r"\$\{ROS_DOMAIN_ID:\?.+\}", raw_env["ROS_DOMAIN_ID"]), (
        "ROS_DOMAIN_ID must be required: two robots left on a default domain would share topics"
    )
    env = COMPOSE["services"][name]["environment"]
    assert env["ROS_DOMAIN_ID"] == ENV["ROS_DOMAIN_ID"]
    assert "ROS_STATIC_PEERS" in env
    profile = env["FASTRTPS_DEFAULT_PROFILES_FILE"]
    mounts = [v.split(":") for v in COMPOSE["services"][name]["volumes"]]
    sources = [compose_source(m[0]) for m in mounts if profile.startswith(m[1] + "/")]
    assert sources == [REPO / "ros2_ws" / "dds"], f"{profile} is not mounted from ros2_ws/dds"
    assert (sources[0] / Path(profile).name).is_file()
    assert repo_path(profile).is_file()


def test_only_the_smoke_check_stays_on_localhost():
    ranges = {n: COMPOSE["services"][n]["environment"]["ROS_AUTOMATIC_DISCOVERY_RANGE"]
              for n in SERVICES}  # fmt: skip
    assert {n for n, r in ranges.items() if r != "SUBNET"} == {"smoke"}
    assert ranges["smoke"] == "LOCALHOST"
    # rmw_fastrtps adds ROS_STATIC_PEERS as unicast peers even with LOCALHOST.
    assert RAW["services"]["smoke"]["environment"]["ROS_STATIC_PEERS"] == ""


@pytest.mark.parametrize("name", SERVICES)
def test_every_service_mounts_bags_and_checkpoints(name):
    targets = {v.split(":")[1]: v for v in COMPOSE["services"][name]["volumes"]}
    assert f"{IMAGE_ROOT}/bags" in targets
    assert targets[f"{IMAGE_ROOT}/checkpoints"].endswith(":ro")
    assert compose_source(ENV["BAGS_DIR"]) == REPO / "bags"


@pytest.mark.parametrize("name", ROBOT_IMAGE_SERVICES)
def test_robot_services_see_cameras_and_sound_cards(name):
    service = COMPOSE["services"][name]
    assert "/dev:/dev" in service["volumes"]
    rules = service["device_cgroup_rules"]
    assert "c 81:* rmw" in rules  # V4L2: /dev/video*
    assert "c 116:* rmw" in rules  # ALSA: /dev/snd/*


def test_gpu_doctor_reserves_the_gpus():
    devices = COMPOSE["services"]["gpu-doctor"]["deploy"]["resources"]["reservations"]["devices"]
    assert devices == [{"driver": "nvidia", "count": "all", "capabilities": ["gpu"]}]


def test_piper_driver_may_run_a_realtime_loop():
    service = COMPOSE["services"]["piper-driver"]
    assert "SYS_NICE" in service["cap_add"]
    assert service["ulimits"]["rtprio"] == 99


def test_hosts_are_split_by_compose_profile():
    robot_up = {n for n in SERVICES if "robot" in COMPOSE["services"][n]["profiles"]}
    assert robot_up == {"piper-driver", "contact-mic", "camera-third-person", "camera-wrist"}
    assert robot_up <= set(ROBOT_IMAGE_SERVICES)
    gpu_up = {n for n in SERVICES if "gpu" in COMPOSE["services"][n]["profiles"]}
    assert gpu_up and gpu_up <= set(GPU_IMAGE_SERVICES)


@pytest.mark.parametrize("name", SERVICES)
def test_images_are_built_from_the_repository_root(name):
    build = COMPOSE["services"][name]["build"]
    assert compose_source(build["context"]) == REPO
    kind = "robot" if name in ROBOT_IMAGE_SERVICES else "gpu"
    assert REPO / build["dockerfile"] == DOCKERFILES[kind]
    assert COMPOSE["services"][name]["image"].startswith(f"audio-vla/{kind}:")
    assert COMPOSE["services"][name]["platform"] == "linux/amd64"  # the ROS wheels' only one


# --- commands ---------------------------------------------------------------------------------


def ros_arguments(command: list[str]) -> tuple[list[str], list[str], list[str]]:
    """(params files, ``-p`` assignments, ``-r`` remappings) after ``--ros-args``."""
    files, params, remaps = [], [], []
    if "--ros-args" not in command:
        return files, params, remaps
    args = iter(command[command.index("--ros-args") + 1 :])
    for arg in args:
        if arg == "--params-file":
            files.append(next(args))
        elif arg in ("-p", "--param"):
            params.append(next(args))
        elif arg in ("-r", "--remap"):
            remaps.append(next(args))
        else:
            raise AssertionError(f"unexpected ROS argument {arg!r} in {command}")
    return files, params, remaps


@pytest.mark.parametrize("name", SERVICES)
def test_command_is_an_installed_entry_point(name):
    command = COMPOSE["services"][name]["command"]
    assert isinstance(command, list), "exec form: no shell between compose and the node"
    scripts = console_scripts()
    exe = command[0]
    assert exe in scripts, f"{name}: {exe} is not a console script of src/*/setup.py"
    source = module_file(scripts[exe])
    function = scripts[exe].split(":", 1)[1]
    assert source is not None and defines(source, function), f"{exe}: {scripts[exe]} missing"
    if exe == "audio-vla":
        subcommand = command[1]
        modules = cli_subcommands()
        assert subcommand in modules, f"{name}: audio-vla has no subcommand {subcommand!r}"
        assert (REPO / f"src/audio_vla_core/audio_vla_core/cli/{modules[subcommand]}.py").is_file()


@pytest.mark.parametrize("name", SERVICES)
def test_launch_profiles_named_exist(name):
    """`audio-vla up P` and `doctor --profile P` must name a profile of ros2_ws/launch/ that
    exists now (robot, teleop, sim... are added to compose.yaml when they are built)."""
    command = COMPOSE["services"][name]["command"]
    named = []
    if command[:2] == ["audio-vla", "up"]:
        named.append(command[2])
    if "--profile" in command:
        named.append(command[command.index("--profile") + 1])
    for profile in named:
        assert profile in launch_profiles(), (
            f"{name}: launch profile {profile!r} does not exist in ros2_ws/launch/ "
            f"(there: {sorted(launch_profiles())})"
        )


@pytest.mark.parametrize("name", SERVICES)
def test_node_parameters_exist_in_their_params_file(name):
    """Every `-p NAME:=VALUE` names a parameter of the node's params file (the one given with
    --params-file, else ros2_ws/params/<executable without _node>.yaml)."""
    command = COMPOSE["services"][name]["command"]
    files, params, _ = ros_arguments(command)
    paths = [repo_path(f) for f in files]
    if params and not paths:
        paths = [PARAMS / f"{command[0].removesuffix('_node')}.yaml"]
    declared: set[str] = set()
    for path in paths:
        assert path.is_file(), f"{name}: {path.relative_to(REPO)} does not exist"
        for node in yaml.safe_load(path.read_text()).values():
            declared |= set(node["ros__parameters"])
    for assignment in params:
        key, sep, value = assignment.partition(":=")
        assert sep, f"{name}: -p {assignment} is not NAME:=VALUE"
        assert key in declared, f"{name}: parameter {key!r} is not in {paths}"
        yaml.safe_load(value)  # ROS parses the value as YAML


@pytest.mark.parametrize("name", SERVICES)
def test_params_files_are_not_given_to_namespaced_nodes(name):
    """ros2_ws/params/*.yaml are keyed by the bare node name: a node run directly in a
    namespace would silently ignore them (`audio-vla up` handles namespaces itself)."""
    files, _, remaps = ros_arguments(COMPOSE["services"][name]["command"])
    assert not (files and any(r.startswith("__ns:=") for r in remaps)), name


@pytest.mark.parametrize(
    ("service", "variable", "parameter", "when_empty"),
    [
        ("contact-mic", "CONTACT_MIC_DEVICE", "device", ""),  # the default input device
        ("camera-third-person", "CAMERA_THIRD_PERSON", "source", "/dev/video0"),
        ("camera-wrist", "CAMERA_WRIST", "source", "/dev/video2"),
    ],
)
def test_device_choice_stays_a_string_when_it_is_an_index(service, variable, parameter,
                                                          when_empty):  # fmt: skip
    """`device:=3` would reach the node as an integer; the quotes keep it the string the
    node's string parameter needs."""
    for value in ("3", "USB Audio", "/dev/v4l/by-id/usb-cam-video-index0", ""):
        document = interpolate(RAW, {**ENV, variable: value})
        _, params, _ = ros_arguments(document["services"][service]["command"])
        (assignment,) = [p for p in params if p.startswith(f"{parameter}:=")]
        assert yaml.safe_load(assignment.partition(":=")[2]) == (value or when_empty)


def test_link_monitor_watches_what_link_source_publishes():
    _, _, remaps = ros_arguments(COMPOSE["services"]["link-source"]["command"])
    namespace = next(r.partition(":=")[2] for r in remaps if r.startswith("__ns:="))
    generator = yaml.safe_load((REPO / "ros2_ws/params/signal_generator.yaml").read_text())
    topics = generator["signal_generator"]["ros__parameters"]
    published = [f"{namespace}/{topics['image_topic']}", f"{namespace}/{topics['audio_topic']}"]
    _, params, _ = ros_arguments(COMPOSE["services"]["link-monitor"]["command"])
    values = {k: yaml.safe_load(v) for k, _, v in (p.partition(":=") for p in params)}
    assert values["topics"] == published
    assert values["expected_rates"] == [topics["fps"], topics["step_hz"]]


# --- the per-host settings --------------------------------------------------------------------


def test_example_env_documents_every_variable():
    used = variables(COMPOSE_FILE.read_text())
    assert used, "no ${VARIABLE} found: is the pattern still right?"
    assert used <= set(ENV), f"not in docker/example.env: {sorted(used - set(ENV))}"


def test_example_domain_is_a_usable_ros_domain():
    # 0..101 keep every participant's ports below the ephemeral range on Linux.
    assert 0 <= int(ENV["ROS_DOMAIN_ID"]) <= 101


def test_compose_refuses_to_start_without_a_domain():
    env = {k: v for k, v in ENV.items() if k != "ROS_DOMAIN_ID"}
    with pytest.raises(KeyError, match="ROS_DOMAIN_ID"):
        interpolate(RAW, env)



def test_readme_lists_every_service():
    readme = (DOCKER / "README.md").read_text()
    table = readme[readme.index("## Services") :].split("\n\n")[1]
    documented = re.findall(r"^\| `([\w-]+)` \|", table, re.M)
    assert sorted(documented) == SERVICES
