"""Pure helpers: deterministic test signals, message conversions and topic statistics."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from audio_vla_core.ros.conversions import audio_to_msg, image_to_msg, msg_to_audio, msg_to_image
from audio_vla_core.signals import pattern_image, read_counter, tone
from audio_vla_core.topic_stats import TopicStats


@pytest.mark.parametrize("index", [0, 1, 255, 256, 70_000, 2**31 + 5])
def test_counter_round_trips(index):
    assert read_counter(pattern_image(index)) == index


def test_patterns_differ_between_frames():
    assert not np.array_equal(pattern_image(3), pattern_image(4))


def test_tone_is_continuous_across_blocks():
    whole = tone(0, 3528, channels=2, sample_rate=44100, freq_hz=440.0)
    halves = np.concatenate(
        [
            tone(0, 1764, channels=2, sample_rate=44100, freq_hz=440.0),
            tone(1764, 1764, channels=2, sample_rate=44100, freq_hz=440.0),
        ]
    )
    np.testing.assert_array_equal(whole, halves)
    spectrum = np.abs(
        np.fft.rfft(tone(0, 44100, channels=2, sample_rate=44100, freq_hz=440.0), axis=0)
    )
    assert list(np.argmax(spectrum, axis=0)) == [440, 880]


def test_image_message_round_trip():
    image = pattern_image(9, 48, 64)
    msg = image_to_msg(image, Time(sec=1, nanosec=2), "cam")
    assert (msg.height, msg.width, msg.step, msg.encoding) == (48, 64, 192, "rgb8")
    assert bytes(msg.data[:3]) == image[0, 0].tobytes()
    np.testing.assert_array_equal(msg_to_image(msg), image)


def test_audio_message_is_interleaved():
    block = np.array([[0.1, -0.1], [0.2, -0.2], [0.3, -0.3]], dtype=np.float32)
    msg = audio_to_msg(block, first_frame=1764, sample_rate=44100, stamp=Time(sec=3))
    assert (msg.channels, msg.frames, msg.first_frame) == (2, 3, 1764)
    np.testing.assert_array_equal(
        np.asarray(msg.data), np.float32([0.1, -0.1, 0.2, -0.2, 0.3, -0.3])
    )
    np.testing.assert_array_equal(msg_to_audio(msg), block)
    msg.frames = 4
    with pytest.raises(ValueError, match="holds 6 samples, header says 4 frames x 2 channels"):
        msg_to_audio(msg)


def test_topic_stats():
    stats = TopicStats(window_s=1.0)
    for i in range(26):
        stats.add(i * 0.04, 100)
    stats.add(1.2, 100)  # a 200 ms gap
    assert stats.count == 27
    assert stats.max_gap_s == pytest.approx(0.2)
    assert stats.mean_rate() == pytest.approx(26 / 1.2)
    assert stats.recent_rate(1.2) == pytest.approx(22.0)  # 21 arrivals in [0.2, 1.0] + 1.2
    assert stats.summary(1.2)["count"] == 27
