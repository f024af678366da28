"""rosbag2 ``metadata.yaml`` (format version 9, as ros2 bag on Jazzy writes it)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

METADATA_FILE = "metadata.yaml"
VERSION = 9


@dataclass
class TopicRecord:
    name: str
    type: str
    qos: list[dict[str, Any]]
    type_hash: str
    count: int = 0


@dataclass
class FileRecord:
    """One MCAP file of a (possibly split) bag: its name in the folder, span and count."""

    path: str
    start_ns: int = 0
    end_ns: int = 0
    count: int = 0

    def add(self, log_time_ns: int) -> None:
        self.start_ns = log_time_ns if not self.count else min(self.start_ns, log_time_ns)
        self.end_ns = max(self.end_ns, log_time_ns)
        self.count += 1

    def document(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "starting_time": {"nanoseconds_since_epoch": self.start_ns},
            "duration": {"nanoseconds": max(0, self.end_ns - self.start_ns)},
            "message_count": self.count,
        }


@dataclass
class BagSummary:
    files: list[FileRecord]
    topics: list[TopicRecord]
    start_ns: int = 0
    end_ns: int = 0
    custom_data: Mapping[str, str] = field(default_factory=dict)
    compression: str = ""

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics)

    def document(self) -> dict[str, Any]:
        duration = max(0, self.end_ns - self.start_ns)
        return {
            "rosbag2_bagfile_information": {
                "version": VERSION,
                "storage_identifier": "mcap",
                "relative_file_paths": [f.path for f in self.files],
                "duration": {"nanoseconds": duration},
                "starting_time": {"nanoseconds_since_epoch": self.start_ns},
                "message_count": self.message_count,
                "topics_with_message_count": [
                    {
                        "topic_metadata": {
                            "name": t.name,
                            "type": t.type,
                            "serialization_format": "cdr",
                            "offered_qos_profiles": t.qos,
                            "type_description_hash": t.type_hash,
                        },
                        "message_count": t.count,
                    }
                    for t in self.topics
                ],
                # Compression is inside the MCAP chunks (storage-level), as with ros2 bag's
                # `--storage-preset-profile zstd_fast`, so rosbag2 sees no file compression.
                "compression_format": "",
                "compression_mode": "",
                "files": [f.document() for f in self.files],
                "custom_data": dict(self.custom_data) or None,
                "ros_distro": "jazzy",
            }
        }

    def write(self, folder: Path) -> Path:
        path = folder / METADATA_FILE
        tmp = path.with_suffix(".tmp")
        tmp.write_text(yaml.safe_dump(self.document(), sort_keys=False))
        tmp.replace(path)
        return path


def qos_dicts(profiles: Sequence[Any]) -> list[dict[str, Any]]:
    """rclpy QoSProfiles (as offered by the publishers) in metadata v9 form."""

    def duration(d: Any) -> dict[str, int]:
        ns = d.nanoseconds
        return {"sec": ns // 10**9, "nsec": ns % 10**9}

    return [
        {
            "history": p.history.name.lower(),
            "depth": p.depth,
            "reliability": p.reliability.name.lower(),
            "durability": p.durability.name.lower(),
            "deadline": duration(p.deadline),
            "lifespan": duration(p.lifespan),
            "liveliness": p.liveliness.name.lower(),
            "liveliness_lease_duration": duration(p.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": p.avoid_ros_namespace_conventions,
        }
        for p in profiles
    ]
