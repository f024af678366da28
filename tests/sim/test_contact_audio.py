"""Sound library, resampling, contact tracking and the audio mix (pure)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import soundfile

from audio_vla_sim.contact_audio import AudioConfig, ContactAudio
from audio_vla_sim.contacts import IMPACT, SCRAPE, ContactSample, ContactTracker, SoundEvent
from audio_vla_sim.errors import SoundLibraryError
from audio_vla_sim.resample import resample
from audio_vla_sim.sound_library import SoundLibrary

MICS = np.array([(0.3, 0.1, 0.05), (0.3, -0.2, -0.02)])  # gripper (near the contacts), table


def tone(freq: float, rate: int, seconds: float = 0.5) -> np.ndarray:
    return np.sin(2 * np.pi * freq * np.arange(int(rate * seconds)) / rate)


def peak_hz(x: np.ndarray, rate: int) -> float:
    spectrum = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    return float(np.fft.rfftfreq(len(x), 1 / rate)[np.argmax(spectrum)])


def test_resampling_48k_to_44k1_keeps_pitch_and_level_and_rejects_aliases():
    out = resample(tone(1000.0, 48000), 44100 / 48000)
    assert len(out) == 22050
    assert peak_hz(out, 44100) == pytest.approx(1000.0, abs=3)
    assert np.sqrt(np.mean(out[200:-200] ** 2)) == pytest.approx(np.sqrt(0.5), rel=0.01)
    alias = resample(tone(23000.0, 48000), 44100 / 48000)  # above the new Nyquist: removed
    assert np.sqrt(np.mean(alias[200:-200] ** 2)) < 0.01


def sample(key=("board", "eraser"), force=2.0, slip=0.0) -> ContactSample:
    return ContactSample(key, ("felt", "melamine"), force, slip, 0.1, 0.045, (0.3, 0.1, 0.01))


def test_tracker_impact_on_touch_then_scrape_while_sliding_and_rearm_after_parting():
    tracker = ContactTracker()
    assert tracker.update(0.000, []) == []
    (hit,) = tracker.update(0.002, [sample()])
    assert hit.kind == IMPACT and hit.t == 0.002
    assert tracker.update(0.004, [sample(slip=0.0)]) == []  # resting: silent
    (scrape,) = tracker.update(0.006, [sample(slip=0.1)])
    assert (scrape.kind, scrape.t, scrape.t_end) == (SCRAPE, 0.004, 0.006)
    tracker.update(0.008, [])
    assert tracker.update(0.010, [sample()]) == []  # 4 ms apart: chatter, not a new hit
    tracker.update(0.012, [])
    assert [e.kind for e in tracker.update(0.050, [sample()])] == [IMPACT]
    assert tracker.update(0.052, [sample(key=("a", "b"), force=0.001)]) == []  # inaudible


def test_library_lookup_by_pair_interaction_and_nearest_force(library: SoundLibrary):
    hit = library.lookup(("melamine", "felt"), IMPACT, 5.0)
    assert (hit.materials, hit.interaction, hit.force_n) == (("felt", "melamine"), IMPACT, 6.0)
    assert library.lookup(("felt", "melamine"), IMPACT, 1.5).force_n == 1.0
    assert library.lookup(("felt", "melamine"), SCRAPE, 4.0).force_n == 5.0
    assert library.lookup(("glass", "glass"), IMPACT, 1.0).materials == ("default", "default")
    assert library.sample_rate == 44100
    assert all(abs(s.samples[0]) > 1e-3 for s in library.sounds)  # onsets at sample 0


def write_library(folder: Path, rows: list[dict[str, str]], rate: int = 48000) -> Path:
    folder.mkdir()
    soundfile.write(folder / "a.wav", 0.5 * tone(800.0, rate, 0.1), rate)
    with (folder / "index.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return folder


ROW = {"file": "a.wav", "material_a": "wood", "material_b": "steel", "interaction": "impact",
       "force_n": "2"}


def test_library_of_48k_recordings_is_resampled(tmp_path: Path):
    lib = SoundLibrary.load(write_library(tmp_path / "lib", [ROW]), 44100)
    (sound,) = lib.sounds
    assert sound.materials == ("steel", "wood")
    assert len(sound.samples) == pytest.approx(4410, abs=2)
    assert peak_hz(sound.samples, 44100) == pytest.approx(800.0, abs=15)


@pytest.mark.parametrize(("row", "message"), [
    ({**ROW, "interaction": "rub"}, r"index.csv:2: interaction 'rub' is not one of impact"),
    ({**ROW, "force_n": "hard"}, r"index.csv:2: force_n and size_m must be numbers"),
    ({**ROW, "file": "missing.wav"}, r"index.csv:2: cannot read .*missing.wav"),
    ({k: v for k, v in ROW.items() if k != "force_n"}, r"missing column\(s\) force_n"),
])
def test_bad_library_rows_are_one_line_errors(tmp_path: Path, row, message):
    with pytest.raises(SoundLibraryError, match=message):
        SoundLibrary.load(write_library(tmp_path / "lib", [row]), 44100)


def event(kind: str, t: float, t_end: float | None = None, force: float = 2.0,
          size: float = 0.045, speed: float = 0.1) -> SoundEvent:
    return SoundEvent(kind, t, t if t_end is None else t_end, ("board", "eraser"),
                      ("felt", "melamine"), force, speed, size, (0.3, 0.1, 0.01))


def stream(audio: ContactAudio, until: float) -> np.ndarray:
    return np.concatenate([b.data for b in audio.pop_ready(until)])


def test_chunks_are_one_25hz_step_contiguous_and_silent_without_events(library):
    audio = ContactAudio(library)
    blocks = audio.pop_ready(0.1)
    assert [(b.first_frame, b.data.shape) for b in blocks] == [(0, (1764, 2)), (1764, (1764, 2))]
    assert not np.any(blocks[0].data) and not np.any(blocks[1].data)
    assert audio.pop_ready(0.1) == []


def test_impact_onset_lands_on_its_frame_and_scales_with_force(library):
    soft, hard = ContactAudio(library), ContactAudio(library)
    soft.add(event(IMPACT, 0.0123, force=1.0), MICS)
    hard.add(event(IMPACT, 0.0123, force=4.0), MICS)
    a, b = stream(soft, 0.2), stream(hard, 0.2)
    assert np.flatnonzero(a[:, 0])[0] == round(0.0123 * 44100)
    ratio = np.abs(b).max() / np.abs(a).max()
    assert ratio == pytest.approx(4.0 ** 0.6, rel=0.05)  # same recording (1 N), gain F^0.6
    assert np.abs(a[:, 0]).max() > np.abs(a[:, 1]).max()  # the gripper's mic is nearer


def test_smaller_objects_ring_higher(library):
    big, small = ContactAudio(library), ContactAudio(library)
    big.add(event(IMPACT, 0.0, size=0.045), MICS)
    small.add(event(IMPACT, 0.0, size=0.045 / 4), MICS)
    f_big = peak_hz(stream(big, 0.12)[:, 0], 44100)
    f_small = peak_hz(stream(small, 0.12)[:, 0], 44100)
    assert f_small == pytest.approx(2.0 * f_big, rel=0.1)  # (size ratio) ** 0.5


def test_continuous_contact_is_stretched_to_its_duration(library):
    audio = ContactAudio(library, AudioConfig())
    for k in range(250):  # 1 s of sliding in 4 ms segments: longer than the 0.25 s recording
        audio.add(event(SCRAPE, k * 0.004, (k + 1) * 0.004), MICS)
    out = stream(audio, 1.2)[:, 0]
    rate = 44100
    per_100ms = [np.sqrt(np.mean(out[i:i + rate // 10] ** 2)) for i in range(0, rate, rate // 10)]
    assert min(per_100ms) > 0.3 * max(per_100ms)  # sounds all the way, no gaps
    assert not np.any(out[rate + 10:])  # and stops when the contact does
