"""ros2_ws/dds/fastdds_two_hosts.xml: valid for the pinned Fast DDS, naming the transports it
claims, and carrying the robot's streams between two hosts on different subnets."""

from __future__ import annotations

import json
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import xmlschema
from deploy_files import EXAMPLE_ENV, IMAGE_ROOT, REPO, interpolate, load_compose, read_env_file

from support.processes import wait_for

PROFILE = REPO / "ros2_ws" / "dds" / "fastdds_two_hosts.xml"
PACKAGED = REPO / "src/audio_vla_core/audio_vla_core/config/fastdds_localhost.xml"
NS = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
IMAGE_BYTES = 640 * 480 * 3  # one rgb8 camera frame


def fastdds_schema() -> xmlschema.XMLSchema:
    """The XSD that ships with the pinned Fast DDS wheel (ros-fastrtps, in <venv>/share)."""
    path = Path(sys.prefix) / "share" / "fastRTPS_profiles.xsd"
    assert path.is_file(), f"{path} missing: is ros-fastrtps installed (make setup)?"
    return xmlschema.XMLSchema(str(path))


def transports(root: ET.Element) -> dict[str, ET.Element]:
    return {
        d.findtext("dds:transport_id", namespaces=NS): d
        for d in root.iterfind(".//dds:transport_descriptor", NS)
    }


def transport_of_type(root: ET.Element, kind: str) -> ET.Element:
    (descriptor,) = [
        d for d in transports(root).values() if d.findtext("dds:type", namespaces=NS) == kind
    ]
    return descriptor


@pytest.fixture(scope="module")
def schema() -> xmlschema.XMLSchema:
    return fastdds_schema()


@pytest.fixture(scope="module")
def root() -> ET.Element:
    return ET.parse(PROFILE).getroot()


def test_profile_is_valid_for_the_pinned_fast_dds(schema):
    schema.validate(str(PROFILE))


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("segment_size>", "segmentSize>"),
        ("<type>UDPv4</type>", "<type>UDP</type>"),
        ("<maxInitialPeersRange>32<", "<maxInitialPeersRange>many<"),
    ],
)
def test_schema_rejects_a_broken_profile(schema, old, new):
    """The validation is real: the same file with one mistake is refused."""
    text = PROFILE.read_text()
    assert old in text
    assert not schema.is_valid(text.replace(old, new))


def test_default_participant_uses_exactly_shm_and_udpv4(root):
    descriptors = transports(root)
    kinds = {tid: d.findtext("dds:type", namespaces=NS) for tid, d in descriptors.items()}
    assert sorted(kinds.values()) == ["SHM", "UDPv4"]
    (participant,) = root.iterfind(".//dds:participant", NS)
    assert participant.get("is_default_profile") == "true"
    used = [t.text for t in participant.iterfind("dds:rtps/dds:userTransports/dds:transport_id",
                                                 NS)]  # fmt: skip
    assert sorted(used) == sorted(descriptors)
    assert participant.findtext("dds:rtps/dds:useBuiltinTransports", namespaces=NS) == "false"


def test_shared_memory_segment_is_the_packaged_profiles(root):
    """16 MB, as in the profile every node applies by itself: room for several frames."""
    packaged = ET.parse(PACKAGED).getroot()

    def shm_segment(r: ET.Element) -> int:
        return int(transport_of_type(r, "SHM").findtext("dds:segment_size", namespaces=NS))

    assert shm_segment(root) == shm_segment(packaged) == 16 * 1024 * 1024
    assert shm_segment(root) > 4 * IMAGE_BYTES


def test_reliable_writers_heartbeat_every_100_ms_in_both_profiles(schema, root):
    """So a sample sent as its node stops is acknowledged before the writer goes (3 s default)."""
    packaged = ET.parse(PACKAGED).getroot()
    schema.validate(str(PACKAGED))

    def heartbeat_ns(r: ET.Element) -> int:
        (writer,) = r.iterfind(".//dds:data_writer", NS)
        assert writer.get("is_default_profile") == "true"
        period = writer.find("dds:times/dds:heartbeatPeriod", NS)
        sec, nanosec = (int(period.findtext(f"dds:{k}", namespaces=NS)) for k in ("sec", "nanosec"))
        return sec * 10**9 + nanosec

    assert heartbeat_ns(root) == heartbeat_ns(packaged) == 100_000_000


def test_udp_is_sized_for_images_and_static_peers(root):
    udp = transport_of_type(root, "UDPv4")
    for buffer in ("sendBufferSize", "receiveBufferSize"):
        assert int(udp.findtext(f"dds:{buffer}", namespaces=NS)) >= 4 * IMAGE_BYTES
    # Fast DDS's default of 4 would leave the fifth node process of a host undiscovered.
    assert int(udp.findtext("dds:maxInitialPeersRange", namespaces=NS)) >= 16


# --- two hosts on two subnets -----------------------------------------------------------------


def link_check(host: str, peer_address: str) -> tuple[list[str], dict[str, str]]:
    """compose.yaml's command and environment of ``host`` ("link-source" on the robot PC,
    "link-monitor" on the GPU server), with ROS_STATIC_PEERS naming ``peer_address`` ("" for
    none) and the images' paths mapped onto this tree."""
    settings = {**read_env_file(EXAMPLE_ENV), "ROS_STATIC_PEERS": peer_address}
    service = interpolate(load_compose(), settings)["services"][host]

    def local(value: object) -> str:
        return str(value).replace(IMAGE_ROOT, str(REPO))

    command = [local(a) for a in service["command"]]
    return command, {k: local(v) for k, v in service["environment"].items()}


def summary(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())["topics"]
    except (OSError, ValueError):
        return None


def start_link_check(spawn, ros_env, hosts, out: Path, *, static_peers: bool):
    """The robot PC publishes, the GPU server measures into ``out``; returns the monitor."""
    source, source_env = link_check("link-source", hosts.gpu.address if static_peers else "")
    monitor, monitor_env = link_check("link-monitor", hosts.robot.address if static_peers else "")
    assert source_env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(PROFILE)
    spawn(hosts.robot.command(source), name=f"link-source-{out.stem}",
          env={**ros_env, **source_env})  # fmt: skip
    return spawn(hosts.gpu.command([*monitor, "-p", f"summary_path:={out}"]),
                 name=f"link-monitor-{out.stem}", env={**ros_env, **monitor_env})  # fmt: skip


def test_link_check_crosses_a_router_only_with_static_peers(routed_hosts, spawn, ros_env,
                                                            tmp_path):  # fmt: skip
    """compose.yaml's own link check, on two hosts whose subnets a router joins without
    multicast routing: the 640x480 30 fps stream and the 25 Hz audio arrive at full rate
    when each host names the other in ROS_STATIC_PEERS, and nothing arrives without it."""
    peered, isolated = tmp_path / "peered.json", tmp_path / "isolated.json"
    monitor = start_link_check(spawn, ros_env, routed_hosts("p"), peered, static_peers=True)
    other = start_link_check(spawn, ros_env, routed_hosts("n"), isolated, static_peers=False)

    images, audio = "/link_check/image_raw", "/link_check/audio"
    wait_for(
        lambda: (s := summary(peered)) and s[images]["count"] >= 75 and s[audio]["count"] >= 60,
        30, "2.5 s of images and audio across the router", on_fail=monitor.output,
    )  # fmt: skip
    time.sleep(1.2)  # one more report from the monitor without static peers
    received = summary(peered)
    assert received[images]["mean_rate_hz"] >= 0.9 * 30, received[images]
    assert received[audio]["mean_rate_hz"] >= 0.9 * 25, received[audio]
    assert received[images]["max_gap_s"] < 0.5, received[images]

    nothing = summary(isolated)
    assert nothing is not None, other.output()
    assert nothing[images]["count"] == nothing[audio]["count"] == 0, nothing
