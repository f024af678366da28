#!/usr/bin/env python3
"""Synthesise the small contact-sound library shipped with audio_vla_sim.

The library has the layout real recordings use (48 kHz mono WAV files and an ``index.csv``
keyed by material pair, interaction and force), so recorded sounds can replace it file by file.
Each sound is modal synthesis, deterministic from a fixed seed:

- every material has a few vibration modes (frequency, decay time) and a hardness that sets how
  long the contact pulse lasts (soft felt and rubber: long, dull pulses; steel and ceramic:
  short, bright ones);
- an *impact* is a raised-cosine force pulse whose length shrinks with force (a harder hit is
  brighter) exciting both participants' modes (damped sinusoids), plus a short broadband click;
  its peak level grows with force ** 0.6;
- a *scrape* is noise roughened by a slow random amplitude envelope, shaped in the frequency
  domain by both materials' resonances (Lorentzian peaks) and by the softer one's low-pass;
- oat particles give granular sounds: trains of tiny clicks whose density grows with force.

Run from the repository root: ``python tools/make_sound_library.py [OUT_DIR]`` (default: the
package's ``sounds/`` folder).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import soundfile

RATE = 48_000
SEED = 20240
OUT = Path(__file__).resolve().parents[1] / "src/audio_vla_sim/audio_vla_sim/sounds"

# Material: modes [(Hz, decay s, relative amplitude)], contact pulse at 1 N (s), low-pass (Hz).
MATERIALS: dict[str, tuple[list[tuple[float, float, float]], float, float]] = {
    "wood": ([(190, 0.045, 1.0), (430, 0.03, 0.6), (940, 0.02, 0.35), (2100, 0.01, 0.2)],
             0.0012, 6000),
    "melamine": ([(260, 0.05, 0.8), (790, 0.04, 0.7), (1650, 0.03, 0.5), (3150, 0.02, 0.3)],
                 0.0008, 9000),
    "ceramic": ([(1870, 0.35, 1.0), (3950, 0.25, 0.6), (6150, 0.15, 0.4)], 0.0003, 14000),
    "steel": ([(2450, 0.3, 1.0), (5250, 0.2, 0.6), (8900, 0.12, 0.35)], 0.0002, 16000),
    "plastic": ([(610, 0.06, 1.0), (1450, 0.04, 0.6), (2950, 0.025, 0.4)], 0.0007, 9000),
    "aluminium": ([(920, 0.15, 1.0), (2350, 0.1, 0.6), (4650, 0.06, 0.4)], 0.0004, 12000),
    "felt": ([(350, 0.01, 0.3)], 0.004, 1800),
    "rubber": ([(420, 0.012, 0.4)], 0.003, 2500),
    "oat": ([(2600, 0.004, 0.5), (5200, 0.003, 0.3)], 0.0005, 10000),
    "default": ([(500, 0.05, 1.0), (1500, 0.03, 0.5)], 0.001, 8000),
}
# (material a, material b, size of the smaller participant in m): the pairs the workcell uses.
PAIRS = [
    ("felt", "melamine", 0.045), ("felt", "wood", 0.045), ("melamine", "rubber", 0.0225),
    ("aluminium", "melamine", 0.045), ("aluminium", "wood", 0.045), ("rubber", "wood", 0.0225),
    ("oat", "steel", 0.0045), ("ceramic", "steel", 0.016), ("plastic", "steel", 0.016),
    ("steel", "wood", 0.016), ("ceramic", "rubber", 0.0225), ("default", "default", 0.03),
]
IMPACT_FORCES = (1.0, 6.0)
SCRAPE_FORCES = (1.0, 5.0)


def _modes(t: np.ndarray, a: str, b: str, rng: np.random.Generator) -> np.ndarray:
    out = np.zeros_like(t)
    for name in (a, b):
        for freq, decay, amp in MATERIALS[name][0]:
            f = freq * rng.uniform(0.98, 1.02)
            out += amp * np.exp(-t / decay) * np.sin(2 * np.pi * f * t + rng.uniform(0, 6.3))
    return out


def _lowpass(x: np.ndarray, cutoff: float) -> np.ndarray:
    spectrum = np.fft.rfft(x)
    f = np.fft.rfftfreq(len(x), 1 / RATE)
    return np.fft.irfft(spectrum / np.sqrt(1 + (f / cutoff) ** 4), len(x))


def impact(a: str, b: str, force: float, rng: np.random.Generator) -> np.ndarray:
    softer = max((a, b), key=lambda m: MATERIALS[m][1])
    duration = 0.35 if {"ceramic", "steel", "aluminium"} & {a, b} else 0.2
    t = np.arange(int(duration * RATE)) / RATE
    if "oat" in (a, b):
        x = np.zeros_like(t)
        for _ in range(int(3 + 4 * force)):
            start = int(rng.exponential(0.012) * RATE)
            if start < len(t) - 200:
                tt = t[: len(t) - start]
                x[start:] += rng.uniform(0.3, 1.0) * _modes(tt, "oat", "oat", rng) * \
                    np.exp(-tt / 0.003)
        x += 0.3 * _modes(t, a, b, rng) * np.exp(-t / 0.01)
    else:
        pulse_s = MATERIALS[softer][1] / np.sqrt(force)
        n = max(int(pulse_s * RATE), 2)
        pulse = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)
        ringing = _modes(t, a, b, rng)
        x = np.convolve(ringing, pulse / pulse.sum())[: len(t)]
        click = rng.standard_normal(len(t)) * np.exp(-t / 0.0015)
        x = x + 0.25 * _lowpass(click, MATERIALS[softer][2])
    x = _lowpass(x, MATERIALS[softer][2])
    x *= np.hanning(2 * len(x))[len(x):] ** 0.25  # fade the tail to zero
    return x / np.max(np.abs(x)) * min(0.9, 0.2 * force ** 0.6)


def scrape(a: str, b: str, force: float, rng: np.random.Generator) -> np.ndarray:
    n = int(0.25 * RATE)
    softer = max((a, b), key=lambda m: MATERIALS[m][1])
    noise = rng.standard_normal(n)
    if "oat" in (a, b):  # granular: many tiny clicks
        noise = np.zeros(n)
        count = int(120 * force)
        noise[rng.integers(0, n, count)] = rng.uniform(-1, 1, count)
    spectrum = np.fft.rfft(noise)
    f = np.fft.rfftfreq(n, 1 / RATE)
    shape = np.full_like(f, 0.15)
    for name in (a, b):
        for freq, decay, amp in MATERIALS[name][0]:
            width = 1 / (np.pi * decay * 4)
            shape += amp / (1 + ((f - freq) / max(width, 20)) ** 2)
    shape /= np.sqrt(1 + (f / MATERIALS[softer][2]) ** 4)
    x = np.fft.irfft(spectrum * shape, n)
    rough = np.interp(np.arange(n), np.linspace(0, n, 40), rng.uniform(0.6, 1.0, 40))
    x *= rough
    return x / np.max(np.abs(x)) * min(0.8, 0.15 * force ** 0.6)


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else OUT
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    rows = []
    for a, b, size in PAIRS:
        for kind, forces, make in (("impact", IMPACT_FORCES, impact),
                                   ("scrape", SCRAPE_FORCES, scrape)):
            for force in forces:
                name = f"{a}-{b}_{kind}_{force:g}N.wav"
                soundfile.write(out / name, make(a, b, force, rng), RATE, subtype="PCM_16")
                rows.append({"file": name, "material_a": a, "material_b": b,
                             "interaction": kind, "force_n": f"{force:g}", "size_m": f"{size:g}",
                             "note": "synthesised (tools/make_sound_library.py)"})
    with (out / "index.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    total = sum(p.stat().st_size for p in out.glob("*.wav"))
    print(f"wrote {len(rows)} sounds ({total / 1e6:.2f} MB) and index.csv to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
