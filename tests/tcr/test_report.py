"""Episodes read back from MCAP bags and summarised per method x task x condition."""

from __future__ import annotations

import cv2
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from tcr_bags import START_S, episode_bag, score, write_bag

from audio_vla_core.data.discovery import find_bags
from audio_vla_core.errors import ConfigError
from audio_vla_core.tcr.bags import BagError, read_episode, read_episodes, typestore
from audio_vla_core.tcr.report import aggregate, bar_chart, csv_text, markdown

# (method, condition, task, tcr, success) of each episode
EPISODES = [
    ("audio-vla", "seen", "EAWM", 1.0, True),
    ("audio-vla", "seen", "EAWM", 0.8, False),
    ("audio-vla", "seen", "S5GO", 0.96, True),
    ("audio-vla", "unseen", "EAWM", 0.5, False),
    ("vla", "seen", "EAWM", 0.4, False),
    ("vla", "seen", "S5GO", 0.6, False),
    ("vla", "unseen", "S5GO", 1.0, True),
]


@pytest.fixture
def bags(tmp_path):
    for i, (method, condition, task, tcr, success) in enumerate(EPISODES):
        episode_bag(tmp_path / "eval", f"{i:02d}", method, condition, task, tcr, success)
    return tmp_path / "eval"


def test_table_in_the_papers_layout(bags) -> None:
    results, errors = read_episodes(find_bags([bags]))
    assert errors == [] and len(results) == len(EPISODES)
    assert (results[0].method, results[0].episode_id, results[0].progress) == (
        "audio-vla", "ep-00", pytest.approx(5.0))
    assert markdown(aggregate(results)) == (
        "| Method | EAWM seen SR | EAWM seen TCR | S5GO seen SR | S5GO seen TCR "
        "| EAWM unseen SR | EAWM unseen TCR | S5GO unseen SR | S5GO unseen TCR |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n"
        "| audio-vla | 50 % (1/2) | 0.90 | 100 % (1/1) | 0.96 | 0 % (0/1) | 0.50 | – | – |\n"
        "| vla | 0 % (0/1) | 0.40 | 0 % (0/1) | 0.60 | – | – | 100 % (1/1) | 1.00 |\n"
    )


def test_csv_has_one_row_per_method_condition_and_task(bags) -> None:
    results, _ = read_episodes(find_bags([bags]))
    assert csv_text(aggregate(results)).splitlines() == [
        "method,condition,task,episodes,successes,success_rate,mean_tcr",
        "audio-vla,seen,EAWM,2,1,0.5000,0.9000",
        "audio-vla,seen,S5GO,1,1,1.0000,0.9600",
        "audio-vla,unseen,EAWM,1,0,0.0000,0.5000",
        "vla,seen,EAWM,1,0,0.0000,0.4000",
        "vla,seen,S5GO,1,0,0.0000,0.6000",
        "vla,unseen,S5GO,1,1,1.0000,1.0000",
    ]


def test_bar_chart_is_a_png_with_a_bar_per_method_and_group(bags, tmp_path) -> None:
    results, _ = read_episodes(find_bags([bags]))
    path = tmp_path / "chart.png"
    bar_chart(aggregate(results), path)
    image = cv2.imread(str(path))
    assert image is not None and image.shape[1] > image.shape[0] > 200
    # The two methods' default colours (matplotlib's first two) are both drawn.
    blue, orange = (180, 119, 31), (14, 127, 255)
    for bgr in (blue, orange):
        assert (abs(image.astype(int) - bgr).sum(axis=2) < 30).sum() > 500


def test_the_final_score_is_the_last_one_of_the_episode(tmp_path) -> None:
    scores = [score("ep-1", "S5GO", 0.2, False), score("ep-1", "S5GO", 0.9, True),
              score("ep-0", "S5GO", 0.1, False)]
    bag = write_bag(tmp_path / "b", scores, {"audio_vla.episode_id": "ep-1",
                                             "audio_vla.method": "m",
                                             "audio_vla.condition": "Unseen",
                                             "audio_vla.success": "false"})
    result = read_episode(bag)
    assert (result.tcr, result.success, result.task) == (pytest.approx(0.9), True, "S5GO")
    assert (result.condition, result.operator_success) == ("unseen", False)


def test_a_recorder_bag_takes_the_score_made_while_it_recorded(tmp_path) -> None:
    """The recorder names the episode itself; the final scores of earlier episodes that a
    transient-local subscription delivers when it joins are stamped before the bag started."""
    scores = [score("20261213-1-eawm-aaaa", "EAWM", 0.3, False, stamp_s=START_S - 600),
              score("20261213-2-eawm-bbbb", "EAWM", 0.7, False)]
    bag = write_bag(tmp_path / "rec", scores, {"audio_vla.episode_id": "EAWM_20261213-222930",
                                               "audio_vla.task": "EAWM"})
    result = read_episode(bag, {"audio_vla.method": "teleop", "audio_vla.condition": "seen"})
    assert (result.episode_id, result.tcr, result.method) == (
        "20261213-2-eawm-bbbb", pytest.approx(0.7), "teleop")
    stale = write_bag(tmp_path / "stale", scores[:1], {"audio_vla.method": "m",
                                                       "audio_vla.condition": "seen"})
    with pytest.raises(BagError, match=r"no /tcr/score message scored while the bag was "
                                       r"recorded \(1 from before it\)"):
        read_episode(stale)


def test_unscorable_bags_are_skipped_with_the_reason(tmp_path) -> None:
    ok = {"audio_vla.tcr_episode_id": "e", "audio_vla.method": "m",
          "audio_vla.condition": "seen"}
    s = [score("e", "EAWM", 0.5, False)]
    write_bag(tmp_path / "no_method", s, {**ok, "audio_vla.method": ""})
    write_bag(tmp_path / "other_episode", [score("x", "EAWM", 0.5, False)], ok)
    write_bag(tmp_path / "wrong_task", s, {**ok, "audio_vla.task": "S5GO"})
    write_bag(tmp_path / "bad_verdict", s, {**ok, "audio_vla.success": "maybe"})
    write_bag(tmp_path / "no_topic", [String(data="x")], ok, topic="/chatter",
              msgtype="std_msgs/msg/String")
    write_bag(tmp_path / "wrong_type", [String(data="x")], ok, msgtype="std_msgs/msg/String")
    corrupt = write_bag(tmp_path / "corrupt", s, ok)
    mcap = next(corrupt.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:40])
    results, errors = read_episodes(find_bags([tmp_path]))
    assert results == []
    reasons = {e.args[0].split(": ", 1)[0].rsplit("/", 1)[1]: e.args[0].split(": ", 1)[1]
               for e in errors}
    assert reasons["no_method"].startswith("metadata.yaml custom_data has no 'audio_vla.method'")
    assert reasons["other_episode"] == "no /tcr/score message for episode 'e' (1 for other " \
                                       "episodes)"
    assert reasons["wrong_task"] == "metadata task 'S5GO' but /tcr/score scored 'EAWM'"
    assert reasons["bad_verdict"] == "audio_vla.success must be true or false, got 'maybe'"
    assert reasons["no_topic"] == "no /tcr/score topic"
    assert reasons["wrong_type"].startswith("/tcr/score has type std_msgs/msg/String")
    assert reasons["corrupt"].startswith("unreadable bag")
    assert len(errors) == 7


def test_folders_are_searched_for_bags(tmp_path, bags) -> None:
    assert [b.name for b in find_bags([bags])] == [f"{i:02d}" for i in range(len(EPISODES))]
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="empty: no rosbag2 bag .* in or below it"):
        find_bags([tmp_path / "empty"])
    with pytest.raises(ConfigError, match="missing: no such bag folder"):
        find_bags([tmp_path / "missing"])


def test_tcr_score_is_known_without_embedded_definitions() -> None:
    msg = score("ep-7", "EAWM", 0.25, False, target=120.0)
    decoded = typestore().deserialize_cdr(serialize_message(msg), "audio_vla_msgs/msg/TcrScore")
    assert (decoded.episode_id, decoded.task, decoded.success) == ("ep-7", "EAWM", False)
    assert (decoded.tcr, decoded.target, decoded.progress) == pytest.approx((0.25, 120.0, 30.0))
    assert decoded.header.stamp.sec == START_S + 10
