"""A library of contact recordings, keyed by material pair, interaction type and force.

Format: a folder holding ``index.csv`` and the recordings it names. Columns:

    file, material_a, material_b, interaction, force_n[, size_m][, note]

``file`` is a WAV (or FLAC) path relative to the folder, any sample rate (real contact-mic
recordings are usually 48 kHz), mono or the first channel is used; ``material_a/b`` are the two
participants (order does not matter); ``interaction`` is ``impact`` or ``scrape``; ``force_n`` the
normal force the recording was made with; ``size_m`` the size of the smaller object (default
0.03 m), the reference for pitch shifting. Recordings are resampled to the output rate when the
library is loaded and their leading silence (below -60 dBFS) is trimmed, so a sound starts at
its onset; scrape recordings get a 10 ms loop cross-fade so they can be stretched seamlessly.

Lookup: the entries of the material pair and interaction (falling back to the pair
``default``/``default``, then any pair with that interaction), and among them the one whose force is
closest in log scale.
"""

from __future__ import annotations

import csv
import logging
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import soundfile

from audio_vla_sim.contacts import INTERACTIONS, SCRAPE
from audio_vla_sim.errors import SoundLibraryError
from audio_vla_sim.resample import resample

log = logging.getLogger(__name__)

COLUMNS = ("file", "material_a", "material_b", "interaction", "force_n")
_SILENCE = 10 ** (-60 / 20)
_LOOP_FADE_S = 0.01
DEFAULT_SIZE_M = 0.03


@dataclass(frozen=True)
class Sound:
    file: str
    materials: tuple[str, str]  # sorted
    interaction: str
    force_n: float
    size_m: float
    samples: np.ndarray  # float32 at the library's output rate


def shipped_library_path() -> Path:
    """The small synthesised library inside the package (see tools/make_sound_library.py)."""
    return Path(str(resources.files("audio_vla_sim") / "sounds"))


class SoundLibrary:
    def __init__(self, sounds: list[Sound], sample_rate: int) -> None:
        if not sounds:
            raise SoundLibraryError("the sound library is empty")
        self.sample_rate = sample_rate
        self.sounds = sounds
        self._by_key: dict[tuple[tuple[str, str], str], list[Sound]] = {}
        for s in sounds:
            self._by_key.setdefault((s.materials, s.interaction), []).append(s)
        self._fallbacks: set[tuple[tuple[str, str], str]] = set()

    @classmethod
    def load(cls, folder: str | Path, sample_rate: int) -> SoundLibrary:
        folder = Path(folder)
        index = folder / "index.csv"
        if not index.is_file():
            raise SoundLibraryError(f"sound library {folder}: no index.csv")
        sounds = []
        with index.open(newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
            if missing:
                raise SoundLibraryError(f"{index}: missing column(s) {', '.join(missing)}; "
                                        f"expected {', '.join(COLUMNS)}[, size_m, note]")
            for line, row in enumerate(reader, start=2):
                sounds.append(_load_row(folder, index, line, row, sample_rate))
        return cls(sounds, sample_rate)

    def lookup(self, materials: tuple[str, str], interaction: str, force_n: float) -> Sound:
        key = (tuple(sorted(materials)), interaction)
        candidates = self._by_key.get(key)  # type: ignore[arg-type]
        if candidates is None:
            candidates = self._by_key.get((("default", "default"), interaction)) or [
                s for s in self.sounds if s.interaction == interaction] or self.sounds
            if key not in self._fallbacks:
                self._fallbacks.add(key)  # type: ignore[arg-type]
                log.info("no %s sound for %s; using %s", interaction, "/".join(key[0]),
                         "/".join(candidates[0].materials))
        force = max(force_n, 1e-6)
        return min(candidates, key=lambda s: abs(math.log(force / s.force_n)))


def _load_row(folder: Path, index: Path, line: int, row: dict[str, str],
              sample_rate: int) -> Sound:
    where = f"{index}:{line}"
    interaction = (row.get("interaction") or "").strip()
    if interaction not in INTERACTIONS:
        raise SoundLibraryError(f"{where}: interaction {interaction!r} is not one of "
                                f"{', '.join(INTERACTIONS)}")
    try:
        force = float(row["force_n"])
        size = float(row.get("size_m") or DEFAULT_SIZE_M)
    except ValueError as e:
        raise SoundLibraryError(f"{where}: force_n and size_m must be numbers") from e
    if force <= 0 or size <= 0:
        raise SoundLibraryError(f"{where}: force_n and size_m must be > 0")
    path = folder / row["file"]
    try:
        data, rate = soundfile.read(str(path), dtype="float32", always_2d=True)
    except (OSError, RuntimeError) as e:
        raise SoundLibraryError(f"{where}: cannot read {path}: {e}") from e
    samples = data[:, 0]
    if rate != sample_rate:
        samples = resample(samples, sample_rate / rate)
    loud = np.flatnonzero(np.abs(samples) > _SILENCE)
    if loud.size == 0:
        raise SoundLibraryError(f"{where}: {path.name} is silent")
    samples = samples[loud[0]:]
    if interaction == SCRAPE:
        samples = _loopable(samples, round(_LOOP_FADE_S * sample_rate))
    materials = tuple(sorted((row["material_a"].strip(), row["material_b"].strip())))
    return Sound(row["file"], materials, interaction, force, size,  # type: ignore[arg-type]
                 np.ascontiguousarray(samples, dtype=np.float32))


def _loopable(x: np.ndarray, fade: int) -> np.ndarray:
    """The end cross-faded into the start, so playing it in a loop has no click."""
    if len(x) <= 2 * fade:
        return x
    ramp = np.linspace(0.0, 1.0, fade, dtype=np.float32)
    out = x[:-fade].copy()
    out[:fade] = x[:fade] * ramp + x[-fade:] * (1.0 - ramp)
    return out
