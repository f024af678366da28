"""Which image, audio window, proprio and action rows land at which 25 Hz step, exactly.

The synthetic episode (episode_bags.py): third-person frames stamped 5 ms + i * 33.33 ms,
wrist 12 ms + i * 33.33 ms, audio chunk k at k * 40 ms (frames k * 1764 ...), follower state
j at 1 ms + j * 5 ms, leader j at 3 ms + j * 5 ms, all 2 s long and logged late by 0.5-41 ms.
"""

from __future__ import annotations

import numpy as np
import pytest
from episode_bags import (
    BLOCK,
    CHUNK_NS,
    FRAME_NS,
    MS,
    T0,
    EpisodeBag,
    Stream,
    joint_positions,
)

from audio_vla_core.data.errors import DatasetError
from audio_vla_core.data.index import build_index

STEP = 40 * MS


def newest(stream: Stream, t: int) -> int:
    """Brute force: the last i whose stamp is <= t."""
    return max(i for i, stamp in stream.stamps() if stamp <= t)


def positions(track: int, j: int) -> np.ndarray:
    """Joint state j of a track as the dataset stores it (float32)."""
    return joint_positions(track, j).astype(np.float32)


def test_the_grid_starts_once_every_stream_has_data_and_ends_with_the_first_to_stop(dataset_of):
    episode = dataset_of(EpisodeBag()).episodes[0]
    # the audio window is complete from 40 ms on; the third-person camera stops first, at
    # 5 + 59 * 33.33 = 1971.7 ms: steps at 40, 80, ..., 1960 ms
    assert episode.start_ns == T0 + 40 * MS
    assert episode.steps == 49
    assert episode.step_time(48) == T0 + 1960 * MS


def test_leader_states_with_an_unknown_joint_do_not_count(dataset_of):
    data = dataset_of(EpisodeBag(unknown_leader_gripper=30))
    # leader state 30, the first complete one, is at 3 + 30 * 5 = 153 ms
    assert data.episodes[0].start_ns == T0 + 153 * MS
    assert np.isfinite(data.episodes[0].actions).all()
    np.testing.assert_array_equal(data[0].actions[0], positions(1, 30))


def test_step_zero_by_hand(dataset_of):
    sample = dataset_of(EpisodeBag())[0]
    # at 40 ms: third-person frame 1 (38.3 ms), wrist frame 0 (12 ms; frame 1 is at 45.3 ms)
    assert sample.images["third_person"][0, 0].tolist() == [1, 0, 7]
    assert sample.images["wrist"][0, 0].tolist() == [0, 40, 7]
    # follower state 7 (36 ms), leader states 7, 15, 23 at 40, 80, 120 ms (38, 78, 118 ms)
    np.testing.assert_array_equal(sample.proprio, positions(0, 7))
    np.testing.assert_array_equal(sample.actions[:3], [positions(1, j) for j in (7, 15, 23)])
    # the 1764 frames before 40 ms are chunk 0: frame n holds n * 1e-6 and its negative
    expected = np.arange(BLOCK) * 1e-6
    np.testing.assert_allclose(sample.audio[0], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sample.audio[1], -expected, rtol=0, atol=1e-9)
    assert sample.audio.shape == (2, BLOCK) and sample.audio_missing == 0
    assert sample.action_mask.all() and sample.time_ns == T0 + 40 * MS


@pytest.mark.parametrize("step", [1, 7, 17, 30, 48])
def test_every_input_is_the_newest_by_header_stamp(dataset_of, step):
    bag = EpisodeBag()
    sample = dataset_of(bag)[step]
    t = T0 + 40 * MS + step * STEP
    for c, camera in enumerate(bag.cameras):
        frame = newest(bag.cameras[camera], t)
        assert sample.images[camera][0, 0].tolist() == [frame % 256, 40 * c, 7]
    np.testing.assert_array_equal(sample.proprio, positions(0, newest(bag.proprio, t)))
    for j in range(min(25, 49 - step)):
        np.testing.assert_array_equal(sample.actions[j],
                                      positions(1, newest(bag.leader, t + j * STEP)))
    end = (t - T0) * 44100 // 10**9  # frames captured before t
    np.testing.assert_allclose(sample.audio[0], np.arange(end - BLOCK, end) * 1e-6, atol=1e-9)


def test_receive_times_do_not_move_anything(dataset_of):
    prompt = dataset_of(EpisodeBag(), EpisodeBag(
        cameras={"third_person": Stream(5 * MS, FRAME_NS, 60, 90 * MS),
                 "wrist": Stream(12 * MS, FRAME_NS, 60, 3 * MS)},
        audio=Stream(0, CHUNK_NS, 50, 250 * MS)))
    for step in (0, 20, 48):
        a, b = prompt[step], prompt[49 + step]
        for camera in a.images:
            np.testing.assert_array_equal(a.images[camera], b.images[camera])
        np.testing.assert_array_equal(a.audio, b.audio)
        np.testing.assert_array_equal(a.actions, b.actions)


def test_chunk_past_the_episode_end_is_padded_with_the_last_action_and_masked(dataset_of):
    dataset = dataset_of(EpisodeBag())
    last = dataset[48]
    assert last.action_mask.tolist() == [True] + [False] * 24
    np.testing.assert_array_equal(last.actions, np.repeat(last.actions[:1], 25, axis=0))
    late = dataset[30]
    assert late.action_mask.tolist() == [True] * 19 + [False] * 6
    np.testing.assert_array_equal(late.actions[18:], np.repeat(last.actions[:1], 7, axis=0))


def test_a_dropped_camera_frame_leaves_the_previous_one(dataset_of):
    bag = EpisodeBag(cameras={"third_person": Stream(5 * MS, FRAME_NS, 60, 2 * MS),
                              "wrist": Stream(12 * MS, FRAME_NS, 60, 2 * MS, skip={30, 31})})
    sound, dropped = dataset_of(EpisodeBag(), bag).episodes
    # step 25 is at 1040 ms: wrist frame 30 (1012 ms) is newest, or 29 (978.7 ms) without it;
    # by step 26 (1080 ms) frame 32 (1078.7 ms) has arrived in both
    assert sound.frame_rows["wrist"][25] == 30 and sound.frame_rows["wrist"][26] == 32
    wrist = dataset_of(bag)
    assert wrist[25].images["wrist"][0, 0, 0] == 29 and wrist[26].images["wrist"][0, 0, 0] == 32
    assert dropped.steps == sound.steps


def test_a_dropped_audio_chunk_is_zeros_and_counted(dataset_of):
    sample = dataset_of(EpisodeBag(audio=Stream(0, CHUNK_NS, 50, CHUNK_NS + MS, skip={20})))[20]
    # step 20 (840 ms) wants frames 35280..37043 = chunk 20, which never arrived
    assert sample.audio_missing == BLOCK and not sample.audio.any()


def test_joint_states_are_reordered_by_name(dataset_of):
    # the bag publishes gripper first; the sample has joint1..joint6 then the gripper
    sample = dataset_of(EpisodeBag())[0]
    assert sample.proprio[-1] == np.float32(0.6007) and sample.proprio[0] == np.float32(0.0007)


def test_a_bag_without_the_leader_topic_is_refused(tmp_path, spec):
    folder = EpisodeBag(leader=None).write(tmp_path / "ep")
    with pytest.raises(DatasetError, match="has no /teleop/leader_joint_states"):
        build_index(folder, spec)


def test_a_bag_whose_recorder_died_points_to_recover(tmp_path, spec):
    folder = EpisodeBag().write(tmp_path / "ep")
    mcap = next(folder.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    with pytest.raises(DatasetError, match="audio-vla bag recover"):
        build_index(folder, spec)


def test_an_instructionless_bag_is_refused(tmp_path, spec):
    folder = EpisodeBag(instruction=" ").write(tmp_path / "ep")
    with pytest.raises(DatasetError, match="no audio_vla.instruction"):
        build_index(folder, spec)
