"""Configuration of the contact-microphone node (one ROS parameter per field)."""

from __future__ import annotations

from dataclasses import dataclass

from audio_vla_core.validation import (
    MAX_AUDIO_CHANNELS,
    MAX_RATE_HZ,
    MAX_SAMPLE_RATE,
    check_name,
    check_period,
    check_positive,
    check_topic,
)


@dataclass(frozen=True)
class ContactMicConfig:
    # Input device: an index, or a case-insensitive substring of its name ("" = default input).
    device: str = ""
    sample_rate: int = 44100
    channels: int = 2
    # One chunk per control step: sample_rate / step_hz frames (1764 at 44.1 kHz, 25 Hz).
    step_hz: float = 25.0
    # A WAV/FLAC file to publish instead of a device ("" = capture from the device).
    file: str = ""
    # File source: pace chunks in real time (true) or publish as fast as possible (false).
    realtime: bool = True
    loop: bool = False
    topic: str = "/contact_mic/audio"
    frame_id: str = "contact_mic"
    # Device source: no chunk for this long means the device is gone; it is then reopened.
    stall_timeout: float = 0.5
    reopen_backoff_max: float = 5.0
    diagnostics_period: float = 1.0
    # Device source: SCHED_FIFO priority of the thread PortAudio calls with each block (JACK's
    # process thread, PortAudio's ALSA thread), raised on its first call and never lowered; the
    # worker's forwarding thread gets one less. Above every other real-time thread on the PC
    # (the Piper driver's control loop runs at 50), since capture misses its period whenever one
    # of them is runnable. 0: leave the scheduling as the host API set it.
    realtime_priority: int = 60

    def __post_init__(self) -> None:
        check_positive("sample_rate", self.sample_rate, MAX_SAMPLE_RATE)
        check_positive("channels", self.channels, MAX_AUDIO_CHANNELS)
        check_positive("step_hz", self.step_hz, MAX_RATE_HZ)
        if (self.sample_rate / self.step_hz) % 1:
            raise ValueError(
                f"sample_rate {self.sample_rate} Hz is not a whole number of frames per "
                f"{self.step_hz:g} Hz step"
            )
        check_period("stall_timeout", self.stall_timeout)
        if self.stall_timeout <= 1.0 / self.step_hz:
            raise ValueError(f"stall_timeout must exceed one step ({1.0 / self.step_hz:.3f} s), "
                             f"got {self.stall_timeout}")
        check_period("reopen_backoff_max", self.reopen_backoff_max)
        check_period("diagnostics_period", self.diagnostics_period)
        check_topic("topic", self.topic)
        check_name("frame_id", self.frame_id)
        if not 0 <= self.realtime_priority <= 99:
            raise ValueError(
                f"realtime_priority must be 0 (off) or 1..99, got {self.realtime_priority}"
            )

    @property
    def block_frames(self) -> int:
        return int(self.sample_rate / self.step_hz)
