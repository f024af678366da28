"""Scored episodes out of rosbag2 bags (MCAP), as the recorder writes them.

One bag folder (``metadata.yaml`` + ``*.mcap``) holds one episode. Its ``metadata.yaml`` carries
the episode under ``rosbag2_bagfile_information.custom_data`` (string values):

- ``audio_vla.method``: the policy or method being evaluated (``audio-vla``, ``teleop``, ...)
- ``audio_vla.condition``: ``seen`` or ``unseen``
- ``audio_vla.tcr_episode_id``: the id ``/tcr/start_episode`` returned (recommended)
- ``audio_vla.episode_id``: the recorder's own episode id
- ``audio_vla.task``: ``EAWM`` or ``S5GO`` (optional: the score's own task is used otherwise)
- ``audio_vla.success``: the operator's verdict, ``true`` / ``false`` (optional)

Method and condition may instead be given for all bags that lack them (``defaults``). The topic
``/tcr/score`` (audio_vla_msgs/msg/TcrScore) holds the final score: the last message whose
``episode_id`` is one of the two ids; with no ``tcr_episode_id`` and no id match, the last one
stamped after the bag started (a recorder subscribing to the transient-local topic mid-session
also receives earlier episodes' final scores, stamped before). Bags normally embed their message
definitions; for one that does not, TcrScore is known from the installed ``.msg`` file.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from audio_vla_core.errors import AudioVlaError

SCORE_TOPIC = "/tcr/score"
SCORE_TYPE = "audio_vla_msgs/msg/TcrScore"
TCR_EPISODE_KEY = "audio_vla.tcr_episode_id"
EPISODE_KEY = "audio_vla.episode_id"
METHOD_KEY = "audio_vla.method"
CONDITION_KEY = "audio_vla.condition"
TASK_KEY = "audio_vla.task"
SUCCESS_KEY = "audio_vla.success"
_VERDICTS = {"true": True, "false": False}


class BagError(AudioVlaError):
    """A bag that cannot be scored; the message names the bag and the reason."""


@dataclass(frozen=True)
class EpisodeResult:
    bag: Path
    episode_id: str
    method: str
    condition: str
    task: str
    progress: float
    target: float
    tcr: float
    success: bool
    operator_success: bool | None


def _interface_file(package: str, relative: str) -> Path:
    """An installed interface definition: under AMENT_PREFIX_PATH, or the install prefix of the
    package's Python module (``<prefix>/lib/pythonX.Y/site-packages/<package>``)."""
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin:
        prefixes.append(Path(spec.origin).resolve().parents[4])
    for prefix in prefixes:
        candidate = prefix / "share" / package / relative
        if candidate.is_file():
            return candidate
    raise BagError(f"cannot find {package}/{relative}; is {package} installed?")


@cache
def typestore() -> Any:
    """ROS 2 Jazzy types plus TcrScore, for bags without embedded definitions."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    text = _interface_file("audio_vla_msgs", "msg/TcrScore.msg").read_text()
    store.register(get_types_from_msg(text, SCORE_TYPE))
    return store


def custom_data(bag: Path) -> dict[str, str]:
    """``custom_data`` of the bag's metadata.yaml (rosbag2 metadata version 6 and later)."""
    from audio_vla_core.recording.errors import BagError as UnreadableBag
    from audio_vla_core.recording.inspect import read_metadata

    try:
        custom = read_metadata(bag).get("custom_data")
    except UnreadableBag as e:
        raise BagError(str(e)) from None
    return {str(k): str(v) for k, v in (custom or {}).items()}


def _stamp_ns(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 10**9 + int(msg.header.stamp.nanosec)


def _final_score(reader: Any, bag: Path, custom: dict[str, str]) -> Any:
    connections = [c for c in reader.connections if c.topic == SCORE_TOPIC]
    if not connections:
        raise BagError(f"{bag}: no {SCORE_TOPIC} topic")
    wrong = {c.msgtype for c in connections} - {SCORE_TYPE}
    if wrong:
        raise BagError(f"{bag}: {SCORE_TOPIC} has type {', '.join(wrong)}, not {SCORE_TYPE}")
    scores = [reader.deserialize(raw, c.msgtype)
              for c, _, raw in reader.messages(connections=connections)]
    ids = {custom.get(k, "").strip() for k in (TCR_EPISODE_KEY, EPISODE_KEY)} - {""}
    matching = [m for m in scores if m.episode_id in ids]
    if matching:
        return matching[-1]
    if custom.get(TCR_EPISODE_KEY, "").strip():
        raise BagError(
            f"{bag}: no {SCORE_TOPIC} message for episode {custom[TCR_EPISODE_KEY]!r} "
            f"({len(scores)} for other episodes)"
        )
    during = [m for m in scores if _stamp_ns(m) >= reader.start_time]
    if not during:
        raise BagError(f"{bag}: no {SCORE_TOPIC} message scored while the bag was recorded "
                       f"({len(scores)} from before it)")
    return during[-1]


def _required(custom: dict[str, str], key: str, bag: Path) -> str:
    value = custom.get(key, "").strip()
    if not value:
        raise BagError(
            f"{bag}: metadata.yaml custom_data has no {key!r} (set it when recording, or give a "
            "default for such bags)"
        )
    return value


def read_episode(bag: Path, defaults: Mapping[str, str] | None = None) -> EpisodeResult:
    """The episode of one bag; :class:`BagError` saying why when it cannot be scored.
    ``defaults`` fill custom_data keys the bag lacks (e.g. the method of a folder of runs)."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag2 import ReaderError

    custom = {**(defaults or {}), **{k: v for k, v in custom_data(bag).items() if v.strip()}}
    method = _required(custom, METHOD_KEY, bag)
    condition = _required(custom, CONDITION_KEY, bag).lower()
    try:
        with AnyReader([bag], default_typestore=typestore()) as reader:
            score = _final_score(reader, bag, custom)
    except BagError:
        raise
    except (AnyReaderError, ReaderError, OSError) as e:
        raise BagError(f"{bag}: unreadable bag: {e}") from e
    except Exception as e:  # rosbags on damaged bytes (zstd, struct, type errors, ...)
        raise BagError(f"{bag}: unreadable bag ({type(e).__name__}: {e}); "
                       f"run `audio-vla bag check {bag}`") from e
    task = custom.get(TASK_KEY, "").strip().upper() or score.task.upper()
    if score.task and score.task.upper() != task:
        raise BagError(f"{bag}: metadata task {task!r} but {SCORE_TOPIC} scored {score.task!r}")
    verdict = custom.get(SUCCESS_KEY, "").strip().lower()
    if verdict and verdict not in _VERDICTS:
        raise BagError(f"{bag}: {SUCCESS_KEY} must be true or false, got {verdict!r}")
    return EpisodeResult(
        bag=bag,
        episode_id=score.episode_id,
        method=method,
        condition=condition,
        task=task,
        progress=float(score.progress),
        target=float(score.target),
        tcr=float(score.tcr),
        success=bool(score.success),
        operator_success=_VERDICTS.get(verdict),
    )


def read_episodes(
    bags: Sequence[Path], defaults: Mapping[str, str] | None = None
) -> tuple[list[EpisodeResult], list[BagError]]:
    """Every bag's episode, and the bags that could not be scored (with reasons)."""
    results: list[EpisodeResult] = []
    errors: list[BagError] = []
    for bag in bags:
        try:
            results.append(read_episode(bag, defaults))
        except BagError as e:
            errors.append(e)
    return results, errors
