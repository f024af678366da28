"""Publishing a bag's messages, serialized as recorded, on their recorded timing.

Messages come in log-time order from the MCAP index, file after file for a split bag; each is
published when its offset from
the first message, divided by ``rate``, has elapsed. The last millisecond before a message is
spun rather than slept, so intervals match the recording to well under a millisecond on an idle
machine. `/clock` carries the bag time for nodes run with ``use_sim_time``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.reader import make_reader

from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.files import bag_files

SPIN_S = 0.001


@dataclass(frozen=True)
class BagTopic:
    name: str
    type: str
    reliable: bool
    transient_local: bool


@dataclass(frozen=True)
class Recorded:
    topic: str
    log_time_ns: int
    data: bytes


def topics(folder: Path) -> list[BagTopic]:
    """Every topic of the bag (of any of its files), once."""
    found: dict[str, BagTopic] = {}
    for path in bag_files(folder):
        try:
            with path.open("rb") as f:
                summary = make_reader(f).get_summary()
        except OSError as e:
            raise BagError(f"cannot read {path}: {e.strerror or e}") from None
        except Exception:  # a damaged footer or summary, however it fails
            summary = None
        if summary is None:
            raise BagError(f"{path} has no index; run `audio-vla bag recover {folder}`")
        for channel in summary.channels.values():
            qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "[]")) or [{}]
            found.setdefault(channel.topic, BagTopic(
                channel.topic,
                summary.schemas[channel.schema_id].name,
                qos[0].get("reliability", "reliable") == "reliable",
                qos[0].get("durability") == "transient_local",
            ))
    return list(found.values())


def messages(folder: Path, selected: Sequence[str] | None = None) -> Iterator[Recorded]:
    for path in bag_files(folder):  # split files follow each other in time
        with path.open("rb") as f:
            reader = make_reader(f, validate_crcs=True)
            try:
                for _, channel, message in reader.iter_messages(topics=selected,
                                                                log_time_order=True):
                    yield Recorded(channel.topic, message.log_time, message.data)
            except OSError as e:
                raise BagError(f"cannot read {path}: {e.strerror or e}") from None
            except Exception as e:  # a damaged chunk (zstd, CRC, record framing, ...)
                raise BagError(f"{path} is damaged ({type(e).__name__}: {e}); "
                               f"`audio-vla bag recover {folder}` keeps its intact "
                               f"chunks") from None


def play(
    stream: Iterator[Recorded],
    publish: Callable[[Recorded], None],
    *,
    rate: float = 1.0,
    clock: Callable[[int], None] | None = None,
    should_stop: Callable[[], bool] = lambda: False,
) -> tuple[int, float]:
    """Publish ``stream`` in real time scaled by ``rate``; returns (messages, wall seconds)."""
    start_wall = None
    start_bag = 0
    count = 0
    for record in stream:
        if should_stop():
            break
        if start_wall is None:
            start_wall, start_bag = time.perf_counter(), record.log_time_ns
        due = start_wall + (record.log_time_ns - start_bag) / 1e9 / rate
        remaining = due - time.perf_counter()
        if remaining > SPIN_S:
            time.sleep(remaining - SPIN_S)
        while time.perf_counter() < due:
            pass
        if clock is not None:
            clock(record.log_time_ns)
        publish(record)
        count += 1
    return count, 0.0 if start_wall is None else time.perf_counter() - start_wall
