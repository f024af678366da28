"""The WAV/FLAC file source: blocks, stamps, pacing, looping and format errors."""

from __future__ import annotations

import time

import numpy as np
import pytest
import soundfile as sf

from contact_mic.config import ContactMicConfig
from contact_mic.errors import AudioFileError
from contact_mic.sources import FileSource
from contact_mic.stats import CaptureStats

SR = 44100
BLOCK = 1764


@pytest.fixture
def wav(tmp_path):
    data = np.random.default_rng(3).uniform(-1, 1, size=(BLOCK * 10 + 100, 2)).astype(np.float32)
    path = tmp_path / "contact.flac"
    sf.write(path, data, SR, subtype="PCM_24")
    return path, sf.read(path, dtype="float32")[0]


def read_all(source, limit=100):
    blocks = []
    for _ in range(limit):
        block = source.read(timeout=0.5)
        if block is None and getattr(source, "finished", False):
            break
        if block is not None:
            blocks.append(block)
    return blocks


def test_file_blocks_cover_the_file_exactly(wav):
    path, expected = wav
    with FileSource(ContactMicConfig(file=str(path), realtime=False)) as source:
        blocks = read_all(source)
    assert [b.first_frame for b in blocks] == [k * BLOCK for k in range(11)]
    assert [len(b.data) for b in blocks] == [BLOCK] * 10 + [100]
    np.testing.assert_array_equal(np.concatenate([b.data for b in blocks]), expected)
    stamps = np.diff([b.stamp_ns for b in blocks])
    assert np.all(np.abs(stamps - 40_000_000) <= 1)


def test_file_loops_without_a_gap(wav):
    path, expected = wav
    with FileSource(ContactMicConfig(file=str(path), realtime=False, loop=True)) as source:
        blocks = [source.read(timeout=0.1) for _ in range(25)]
    audio = np.concatenate([b.data for b in blocks])
    np.testing.assert_array_equal(audio[: len(expected)], expected)
    np.testing.assert_array_equal(audio[len(expected) : 2 * len(expected)], expected)
    assert np.all(np.diff([b.first_frame for b in blocks]) == BLOCK)


def test_realtime_file_is_paced_at_25_hz(wav):
    path, _ = wav
    with FileSource(ContactMicConfig(file=str(path), realtime=True)) as source:
        t0 = time.monotonic()
        blocks = read_all(source)
        elapsed = time.monotonic() - t0
    assert len(blocks) == 11
    assert elapsed == pytest.approx(11 * 0.04, abs=0.03)


@pytest.mark.parametrize(
    ("config", "message"),
    [
        (
            dict(sample_rate=48000, step_hz=25.0),
            r"is 2 ch at 44100 Hz; the node is set to 2 ch at 48000 Hz",
        ),
        (dict(channels=1), r"is 2 ch at 44100 Hz; the node is set to 1 ch at 44100 Hz"),
    ],
)
def test_file_format_mismatch_is_explained(wav, config, message):
    path, _ = wav
    with pytest.raises(AudioFileError, match=message):
        FileSource(ContactMicConfig(file=str(path), **config)).open()


def test_missing_file_is_named(tmp_path):
    with pytest.raises(AudioFileError, match=r"cannot read audio file .*nope.wav"):
        FileSource(ContactMicConfig(file=str(tmp_path / "nope.wav"))).open()


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        (dict(sample_rate=44100, step_hz=40.0), "not a whole number of frames per 40 Hz step"),
        (dict(channels=0), "must be > 0"),
        (dict(stall_timeout=0.02), "stall_timeout must exceed one step"),
    ],
)
def test_config_rejects_impossible_settings(fields, message):
    with pytest.raises(ValueError, match=message):
        ContactMicConfig(**fields)


def test_stats_level_and_gaps(wav):
    from contact_mic.sources import CapturedBlock

    stats = CaptureStats(channels=2)
    block = np.full((BLOCK, 2), [0.5, 0.0], dtype=np.float32)
    stats.add(CapturedBlock(0, block, 0))
    stats.add(CapturedBlock(2 * BLOCK, block, 80_000_000, lost_frames=BLOCK))
    values = stats.period(1.0)
    assert values["rms_dbfs_ch0"] == "-6.0" and values["rms_dbfs_ch1"] == "-inf"
    assert values["gaps"] == "1" and values["lost_frames"] == str(BLOCK)
    assert values["rate_hz"] == "2.00"
    assert stats.period(1.0)["rate_hz"] == "0.00"


@pytest.mark.parametrize("priority", [-1, 100])
def test_config_rejects_impossible_realtime_priorities(priority):
    with pytest.raises(ValueError, match=r"realtime_priority must be 0 \(off\) or 1..99"):
        ContactMicConfig(realtime_priority=priority)
