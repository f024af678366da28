"""10 s of demonstration from the sim-teleop profile (piper-sim's scripted leader, the driver
as observer, synthetic sensors, the recorder), read back by rosbags and by mcap_ros2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from audio_vla_core.recording import types
from support.rates import WHOLE_GRAPH_RERUN

AUDIO_VLA = str(Path(sys.executable).parent / "audio-vla")
REPO = Path(__file__).resolve().parents[2]
# topic -> (nominal rate, share of it required in the bag). The arm's 200 Hz streams come from
# piper-sim over an SLCAN pty: when a loaded machine lets the driver fall 64 KB behind, piper-sim
# drops frames (counted as tx_dropped) and the driver's feedback cycles with them. A shared
# 2-core CI runner gave 1654 and 1390 of 2000. What training needs, leader and follower states
# at every 25 Hz step, is the coverage `bag check` reports, asserted below.
RATES = {
    "/cameras/third_person/image_raw": (30.0, 0.9),
    "/cameras/wrist/image_raw": (30.0, 0.9),
    "/contact_mic/audio": (25.0, 0.9),
    "/piper/joint_states": (200.0, 0.5),
    "/teleop/leader_joint_states": (200.0, 0.5),
}


@WHOLE_GRAPH_RERUN
@pytest.mark.slow
def test_ten_seconds_of_sim_teleop(tmp_path, ros_env):
    out = tmp_path / "bags"
    proc = subprocess.run(
        [
            AUDIO_VLA,
            "record",
            "--task",
            "S5GO",
            "--instruction",
            "scoop 5 g of oatmeal",
            "--profile",
            "sim-teleop",
            "--duration",
            "10",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=ros_env,
        cwd=REPO,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (folder,) = [p.parent for p in out.glob("S5GO/*/*/metadata.yaml")]
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        leader = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/teleop/leader_joint_states"
        ]
    for topic, (rate, share) in RATES.items():
        assert counts[topic] >= share * 10 * rate, f"{topic}: {counts[topic]} messages in 10 s"
    assert list(leader[0].name) == [
        "joint1",
        "joint2",
        "joint3",
        "joint4",
        "joint5",
        "joint6",
        "gripper",
    ]
    moved = max(abs(a - b) for a, b in zip(leader[0].position, leader[-1].position, strict=True))
    assert moved > 0.01, "the scripted leader arm moves"
    with (folder / f"{folder.name}_0.mcap").open("rb") as f:
        decoded = list(
            make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/piper/joint_states"]
            )
        )
    assert len(decoded) == counts["/piper/joint_states"]
    check = subprocess.run(
        [AUDIO_VLA, "bag", "check", str(folder)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**ros_env, "COLUMNS": "200"},
    )
    # Best-effort camera frames may be dropped on a loaded 2-core machine; `bag check` names
    # them (exit 1). Leader and follower states must cover the episode either way.
    assert check.returncode in (0, 1) and "Traceback" not in check.stderr
    print(check.stdout)
    coverage = float(check.stdout.split("coverage of 25 Hz steps: ")[1].split("%")[0])
    assert coverage >= 95.0
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["custom_data"]["audio_vla.success"] == "true"
