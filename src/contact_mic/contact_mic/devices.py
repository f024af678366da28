"""Choosing the input device, and saying precisely what it can do when a setting is refused."""

from __future__ import annotations

from typing import Any

from contact_mic.errors import DeviceNotFoundError, UnsupportedSettingsError

COMMON_RATES = (8000, 16000, 22050, 32000, 44100, 48000, 88200, 96000)


def _inputs(sd: Any) -> list[tuple[int, dict]]:
    return [(i, d) for i, d in enumerate(sd.query_devices()) if d["max_input_channels"] > 0]


def _describe(sd: Any, index: int, device: dict) -> str:
    api = sd.query_hostapis(device["hostapi"])["name"]
    return f"[{index}] {device['name']} ({api}, {device['max_input_channels']} in)"


def resolve_device(sd: Any, spec: str) -> int:
    """An index, or the one input device whose name contains ``spec`` (case-insensitive)."""
    inputs = _inputs(sd)
    listing = "; ".join(_describe(sd, i, d) for i, d in inputs) or "none"
    if not spec:
        default = sd.default.device[0]
        if default is None or default < 0:
            raise DeviceNotFoundError(f"no default input device; input devices: {listing}")
        return int(default)
    if spec.isdigit():
        index = int(spec)
        if all(i != index for i, _ in inputs):
            raise DeviceNotFoundError(f"device {index} is not an input device; inputs: {listing}")
        return index
    matches = [(i, d) for i, d in inputs if spec.lower() in d["name"].lower()]
    if not matches:
        raise DeviceNotFoundError(f"no input device matches '{spec}'; input devices: {listing}")
    if len(matches) > 1:
        names = "; ".join(_describe(sd, i, d) for i, d in matches)
        raise DeviceNotFoundError(f"'{spec}' matches several input devices: {names}; use an index")
    return matches[0][0]


def check_settings(sd: Any, index: int, sample_rate: int, channels: int) -> None:
    """Raise, listing the rates and channel counts the device supports, if it cannot do these."""
    try:
        sd.check_input_settings(
            device=index, samplerate=sample_rate, channels=channels, dtype="float32"
        )
        return
    except sd.PortAudioError:
        pass
    device = sd.query_devices(index)
    max_channels = device["max_input_channels"]
    rates = []
    for rate in COMMON_RATES:
        try:
            sd.check_input_settings(
                device=index, samplerate=rate, channels=min(channels, max_channels), dtype="float32"
            )
            rates.append(str(rate))
        except sd.PortAudioError:
            continue
    supported = ", ".join(rates) or "none of the common rates"
    raise UnsupportedSettingsError(
        f"{_describe(sd, index, device)} cannot capture {channels} ch at {sample_rate} Hz; "
        f"it supports 1-{max_channels} channels at {supported} Hz"
    )
