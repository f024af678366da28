"""Errors of the contact-microphone package."""

from __future__ import annotations

from audio_vla_core.errors import AudioVlaError, ConfigError


class ContactMicError(AudioVlaError):
    """Root of contact_mic's errors."""


class DeviceNotFoundError(ContactMicError, ConfigError):
    """No input device matches the configured name or index; the message lists what exists."""


class UnsupportedSettingsError(ContactMicError, ConfigError):
    """The device cannot capture at the configured rate or channel count."""


class DeviceUnavailableError(ContactMicError):
    """PortAudio could not open or start the device (gone, busy, or the server is down)."""


class AudioFileError(ContactMicError, ConfigError):
    """An audio file source cannot be read or does not match the configured format."""
