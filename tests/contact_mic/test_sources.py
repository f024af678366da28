"""The audio sources: the WAV/FLAC file (blocks, stamps, pacing, looping, format errors and
damage) and the device source's reading of its capture worker's records."""

from __future__ import annotations

import io
import subprocess
import threading
import time

import numpy as np
import pytest
import soundfile as sf

from contact_mic.capture_worker import BLOCK as BLOCK_HEADER
from contact_mic.capture_worker import DATA, READY, RECORD
from contact_mic.config import ContactMicConfig
from contact_mic.errors import AudioFileError
from contact_mic.sources import DeviceSource, FileSource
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


def delivered_match(blocks, expected):
    """Every block holds the file's frames at its index, and the indices account for losses."""
    end = 0
    for b in blocks:
        assert b.first_frame == end + b.lost_frames
        np.testing.assert_array_equal(b.data, expected[b.first_frame : b.first_frame + len(b.data)])
        end = b.first_frame + len(b.data)
    return end


def test_a_damaged_stretch_of_flac_is_skipped_and_reading_goes_on(wav, caplog):
    path, expected = wav
    raw = bytearray(path.read_bytes())
    middle = len(raw) // 2
    raw[middle : middle + 200] = bytes(200)
    path.write_bytes(raw)
    with FileSource(ContactMicConfig(file=str(path), realtime=False)) as source:
        blocks = read_all(source)
    assert delivered_match(blocks, expected) == len(expected)  # the end is read again
    lost = sum(b.lost_frames for b in blocks)
    assert 0 < lost <= 4 * BLOCK and source.damaged_blocks == lost // BLOCK
    assert "skipping frames from" in caplog.text and "does not decode" in caplog.text


def test_a_truncated_flac_ends_after_what_it_holds(wav):
    path, expected = wav
    path.write_bytes(path.read_bytes()[: path.stat().st_size * 2 // 3])
    with FileSource(ContactMicConfig(file=str(path), realtime=False)) as source:
        blocks = read_all(source)
        assert source.finished and source.damaged_blocks > 0
    assert 0 < delivered_match(blocks, expected) < len(expected)


def test_blocks_with_samples_that_are_not_finite_are_dropped_as_lost(tmp_path, caplog):
    data = np.zeros((BLOCK * 5, 2), np.float32)
    data[BLOCK * 2 + 7, 1] = np.nan
    data[BLOCK * 3 + 1, 0] = np.inf
    path = tmp_path / "float.wav"
    sf.write(path, data, SR, subtype="FLOAT")
    with FileSource(ContactMicConfig(file=str(path), realtime=False)) as source:
        blocks = read_all(source)
    assert [(b.first_frame, b.lost_frames) for b in blocks] == [
        (0, 0), (BLOCK, 0), (4 * BLOCK, 2 * BLOCK)]
    assert source.damaged_blocks == 2
    assert caplog.text.count("samples that are not finite numbers") == 1  # one damaged stretch


@pytest.mark.parametrize(("name", "content", "message"), [
    ("contact.raw", bytes(400), r"contact.raw: headerless \(RAW\) audio is not supported"),
    ("contact.wav", b"RIFF" + bytes(60), r"cannot read audio file .*contact.wav: "),
    ("folder.wav", None, r"cannot read audio file .*folder.wav"),
])
def test_files_that_are_no_audio_are_audio_file_errors(tmp_path, name, content, message):
    path = tmp_path / name
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    with pytest.raises(AudioFileError, match=message):
        FileSource(ContactMicConfig(file=str(path))).open()


def record(kind: bytes, payload: bytes) -> bytes:
    return RECORD.pack(kind, len(payload)) + payload


def block_record(first: int, lost: int, overflow: int, frames: int = 4) -> bytes:
    samples = np.full((frames, 2), 0.25, np.float32).tobytes()
    return record(DATA, BLOCK_HEADER.pack(first, 10**9, lost, overflow, frames) + samples)


class FakeWorker:
    """A capture worker that has written ``output`` and exited."""

    def __init__(self, output: bytes) -> None:
        self.stdout = io.BytesIO(output)

    def poll(self) -> int:
        return 0


@pytest.mark.parametrize("broken", [
    record(DATA, BLOCK_HEADER.pack(8, 10**9, 0, 0, 4) + bytes(8)),  # fewer frames than announced
    block_record(8, 0, 0)[:-5],  # cut off as the worker died
], ids=["short-block", "cut-off"])
def test_device_overflow_is_counted_and_a_broken_record_ends_the_worker_cleanly(
        monkeypatch, broken):
    output = record(READY, b"Fake mic") + block_record(0, 0, 0) + block_record(8, 4, 1) + broken
    monkeypatch.setattr(subprocess, "Popen", lambda *args, **kw: FakeWorker(output))
    errors: list = []
    monkeypatch.setattr(threading, "excepthook", errors.append)
    source = DeviceSource(ContactMicConfig())
    source.open()
    try:
        first, second = source.read(1.0), source.read(1.0)
        assert source.read(0.2) is None  # the worker's end: the node sees a stall and reopens
    finally:
        source.close()
    assert source.device_name == "Fake mic" and not errors
    assert (first.first_frame, second.first_frame, second.lost_frames) == (0, 8, 4)
    assert source.overflows == 1 and source.unflagged_gaps == 0
    np.testing.assert_array_equal(second.data, np.full((4, 2), 0.25, np.float32))
