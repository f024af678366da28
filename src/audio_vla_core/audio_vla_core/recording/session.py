"""The data collector's episode loop, apart from ROS and the terminal: which key does what,
and what an unattended run (`--duration`) does."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

EXPECTED_RATES_HZ = {"image_raw": 30.0, "audio": 25.0, "joint_states": 200.0, "score": 0.0}
LOW_RATE = 0.9


class Recorder(Protocol):
    def start(self) -> tuple[bool, str, str]:
        """(accepted, episode id, bag folder or the reason for refusing)."""

    def stop(self, success: bool, notes: str) -> tuple[bool, str]:
        """(accepted, message)."""


def expected_rate(topic: str) -> float:
    return next((r for suffix, r in EXPECTED_RATES_HZ.items() if topic.endswith(suffix)), 0.0)


def low_rates(rates: dict[str, float]) -> list[str]:
    """Topics below 90 % of what they should deliver, as warnings."""
    return [
        f"{topic} at {rate:.1f} Hz (expected {expected_rate(topic):g})"
        for topic, rate in rates.items()
        if expected_rate(topic) and rate < LOW_RATE * expected_rate(topic)
    ]


@dataclass
class Session:
    recorder: Recorder
    root: Path | None  # the recorder's bag root; None: an attached recorder's (from its bags)
    episodes: int
    log: Callable[[str], None]
    done: list[tuple[str, bool]] = field(default_factory=list)
    current: tuple[str, Path] | None = None
    quit: bool = False

    @property
    def finished(self) -> bool:
        return self.quit or len(self.done) >= self.episodes

    def start(self) -> None:
        if self.current is not None:
            self.log(f"episode {self.current[0]} is already recording")
            return
        accepted, episode_id, message = self.recorder.start()
        if not accepted:
            self.log(f"cannot start: {message}")
            return
        self.current = (episode_id, Path(message))
        self.log(f"recording {episode_id} ({len(self.done) + 1}/{self.episodes})")

    def stop(self, success: bool, notes: str = "") -> None:
        if self.current is None:
            self.log("no episode is recording")
            return
        episode_id, _ = self.current
        accepted, message = self.recorder.stop(success, notes)
        self.current = None
        self.done.append((episode_id, success))
        self.log(
            f"{'success' if success else 'failure'}: {message}" if accepted else f"stop: {message}"
        )

    def rerecord(self) -> None:
        """Discard the take in progress (moved to <root>/.discarded/) and start it again."""
        if self.current is None:
            self.log("no episode to re-record")
            return
        episode_id, folder = self.current
        self.recorder.stop(False, "discarded for re-recording")
        self.current = None
        trash = (self.root or folder.parents[2]) / ".discarded"  # <root>/<task>/<date>/<id>
        trash.mkdir(parents=True, exist_ok=True)
        if folder.exists():
            shutil.move(str(folder), str(trash / folder.name))
        self.log(f"discarded {episode_id} (kept in {trash}); starting again")
        self.start()

    def stop_quit(self) -> None:
        if self.current is not None:
            self.stop(False, "quit while recording")
        self.quit = True

    @property
    def keys(self) -> dict[str, tuple[str, Callable[[], None]]]:
        return {
            "s": ("start", self.start),
            "y": ("stop: success", lambda: self.stop(True)),
            "n": ("stop: failure", lambda: self.stop(False)),
            "r": ("re-record", self.rerecord),
            "q": ("quit", self.stop_quit),
        }
