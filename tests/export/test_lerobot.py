"""`audio-vla export lerobot`: a LeRobot v3.0 folder its reader accepts, checked field by field
with pyarrow, pandas and OpenCV against the dataset's own samples."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from episode_bags import joint_positions

from audio_vla_core.data.discovery import find_bags
from audio_vla_core.data.index import build_index
from audio_vla_core.data.reader import EpisodeReader
from audio_vla_core.data.spec import DatasetSpec

CAMERAS = ("observation.images.third_person", "observation.images.wrist")
FRAMES = 98  # two episodes of 49 steps


def info(out: Path) -> dict:
    return json.loads((out / "meta/info.json").read_text())


def data(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "data/chunk-000/file-000.parquet")


def episodes(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "meta/episodes/chunk-000/file-000.parquet")


def test_layout(exported):
    files = sorted(str(p.relative_to(exported)) for p in exported.rglob("*") if p.is_file())
    assert files == ["data/chunk-000/file-000.parquet", "meta/episodes/chunk-000/file-000.parquet",
                     "meta/info.json", "meta/stats.json", "meta/tasks.parquet",
                     *[f"videos/{c}/chunk-000/file-000.mp4" for c in CAMERAS]]


def test_info_json(exported):
    meta = info(exported)
    assert meta["codebase_version"] == "v3.0" and meta["fps"] == 25
    assert (meta["total_episodes"], meta["total_frames"], meta["total_tasks"]) == (2, FRAMES, 2)
    assert meta["splits"] == {"train": "0:2"} and meta["chunks_size"] == 1000
    assert meta["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert meta["video_path"] == (
        "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4")
    features = meta["features"]
    assert features["observation.state"]["shape"] == [7]
    assert features["observation.state"]["names"][-1] == "gripper"
    assert features["action"] == {**features["observation.state"]}
    assert features["observation.audio"]["shape"] == [2, 1764]
    assert features["observation.audio"]["dtype"] == "float32"
    for camera in CAMERAS:
        assert features[camera]["dtype"] == "video" and features[camera]["shape"] == [48, 64, 3]
        assert features[camera]["info"]["video.codec"] == "mpeg4"
    for name in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        assert features[name]["shape"] == [1]
    # every non-video feature is a column of the data file, and nothing else is
    columns = set(pq.read_schema(exported / "data/chunk-000/file-000.parquet").names)
    assert columns == {k for k, f in features.items() if f["dtype"] != "video"}


def test_frames_hold_the_dataset_steps(exported, bags):
    frames = data(exported)
    assert len(frames) == FRAMES and frames["index"].tolist() == list(range(FRAMES))
    assert frames["frame_index"].tolist() == list(range(49)) * 2
    assert frames["episode_index"].tolist() == [0] * 49 + [1] * 49
    # LeRobot checks timestamps against fps within each episode
    np.testing.assert_allclose(frames["timestamp"], frames["frame_index"] / 25, atol=1e-6)
    assert frames["timestamp"].dtype == np.float32
    # step 0: follower state 7, leader state 7 (see tests/data/test_alignment.py)
    np.testing.assert_allclose(frames["observation.state"][0], joint_positions(0, 7), rtol=1e-6)
    np.testing.assert_allclose(frames["action"][49], joint_positions(1, 7), rtol=1e-6)
    spec = DatasetSpec(image_size=None)
    episode = build_index(find_bags([str(bags)])[1], spec)
    reader = EpisodeReader(episode, spec)
    for step in (0, 30):
        audio = np.stack(frames["observation.audio"][49 + step])
        np.testing.assert_array_equal(audio, reader.audio(step)[0])
    np.testing.assert_array_equal(np.stack(frames["action"][49:]), episode.actions)


def test_tasks_and_episodes(exported):
    tasks = pd.read_parquet(exported / "meta/tasks.parquet")
    assert tasks.index.name == "task"
    assert int(tasks.loc["place it on the plate"].task_index) == 1
    assert data(exported)["task_index"].tolist() == [0] * 49 + [1] * 49
    eps = episodes(exported)
    assert eps["episode_index"].tolist() == [0, 1] and eps["length"].tolist() == [49, 49]
    assert [list(t) for t in eps["tasks"]] == [["pick up the red cup"], ["place it on the plate"]]
    assert eps["dataset_from_index"].tolist() == [0, 49]
    assert eps["dataset_to_index"].tolist() == [49, 98]
    for camera in CAMERAS:
        assert eps[f"videos/{camera}/from_timestamp"].tolist() == [0.0, 1.96]
        assert eps[f"videos/{camera}/to_timestamp"].tolist() == [1.96, 3.92]
        assert eps[f"videos/{camera}/file_index"].tolist() == [0, 0]
    np.testing.assert_allclose(eps["stats/action/min"][1], joint_positions(1, 7), rtol=1e-6)


@pytest.mark.parametrize("camera", CAMERAS)
def test_videos_decode_with_opencv_frame_by_frame(exported, camera):
    video = cv2.VideoCapture(str(exported / f"videos/{camera}/chunk-000/file-000.mp4"))
    assert int(video.get(cv2.CAP_PROP_FRAME_COUNT)) == FRAMES
    assert video.get(cv2.CAP_PROP_FPS) == pytest.approx(25)
    decoded = []
    while True:
        ok, frame = video.read()
        if not ok:
            break
        decoded.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    assert len(decoded) == FRAMES and decoded[0].shape == (48, 64, 3)
    # red = 8 x the camera frame (conftest.py): episode 2's step 0 shows third-person frame 1
    # or wrist frame 0, its step 48 (1960 ms) frame 58 of both; the codec is lossy
    third_person = camera.endswith("third_person")
    expected = {49: 8 if third_person else 0, 97: 8 * 58 % 256}
    for index, red in expected.items():
        assert abs(np.median(decoded[index][..., 0]) - red) <= 4
        assert abs(np.median(decoded[index][..., 1]) - (60 if third_person else 140)) <= 4


def test_stats_json(exported):
    stats = json.loads((exported / "meta/stats.json").read_text())
    np.testing.assert_allclose(stats["observation.state"]["min"], joint_positions(0, 7),
                               rtol=1e-6)
    np.testing.assert_allclose(stats["action"]["max"], joint_positions(1, 391), rtol=1e-6)
    assert stats["action"]["count"] == [FRAMES] and set(stats["action"]) >= {
        "min", "max", "mean", "std", "count", "q01", "q99"}
    for camera in CAMERAS:
        assert np.shape(stats[camera]["mean"]) == (3, 1, 1) and stats[camera]["count"] == [FRAMES]
        assert 0.0 <= np.min(stats[camera]["min"]) <= np.max(stats[camera]["max"]) <= 1.0
    assert np.shape(stats["observation.audio"]["std"]) == (2, 1)
    assert stats["index"]["max"] == [FRAMES - 1]


def test_refuses_to_write_into_a_non_empty_folder(bags, exported):
    result = subprocess.run([sys.executable, "-m", "audio_vla_core.cli.main", "export",
                             "lerobot", str(bags), str(exported)], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 2 and "exists and is not empty" in result.stderr
    assert "Traceback" not in result.stderr
