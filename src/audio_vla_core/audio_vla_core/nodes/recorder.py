"""recorder_node: records the configured topics, serialized, one MCAP bag per episode.

Subscriptions are made as soon as a topic appears in the graph, with the reliability and
durability its publishers offer (a reliable subscription to a best-effort publisher would get
nothing) and a deep queue. Callbacks only hand the CDR bytes to a writer thread, so the
executor never waits for the disk. Episodes start and stop through `~/start_episode` and
`~/stop_episode`; a full disk stops the episode and keeps what was written.
"""

from __future__ import annotations

import queue
import shutil
import threading
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile

from audio_vla_core.errors import AudioVlaError
from audio_vla_core.recording.episodes import episode_folder
from audio_vla_core.recording.errors import DiskFullError
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.writer import EpisodeWriter, WriterOptions
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.message_types import message_class
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_msgs.srv import StartEpisode, StopEpisode

DEFAULT_TOPICS = (
    "/cameras/third_person/image_raw",
    "/cameras/wrist/image_raw",
    "/contact_mic/audio",
    "/piper/joint_states",
    "/teleop/leader_joint_states",
    "/tcr/score",
)
_SUBSCRIPTION_DEPTH = 200


@dataclass(frozen=True)
class RecorderConfig:
    topics: tuple[str, ...] = DEFAULT_TOPICS
    output_dir: str = "bags"
    compression: str = "zstd"
    chunk_size: int = 4 * 2**20
    flush_period: float = 1.0
    # The episode is refused below this, and stopped if the disk gets this full while recording.
    min_free_gb: float = 1.0
    # Messages waiting for the disk beyond this many MB are dropped, counted and logged.
    queue_limit_mb: int = 512
    diagnostics_period: float = 1.0
    # Stored with every episode for `audio-vla report`: who acted (teleop, audio-vla, vla, ...)
    # and whether the setting was seen in training ("seen" / "unseen" / "").
    method: str = "teleop"
    condition: str = ""

    def __post_init__(self) -> None:
        if not self.topics:
            raise ValueError("parameter 'topics' lists nothing to record")
        WriterOptions(self.compression, self.chunk_size, self.flush_period)  # validates


class _Episode:
    def __init__(self, writer: EpisodeWriter, episode_id: str) -> None:
        self.writer = writer
        self.episode_id = episode_id
        self.queue: queue.SimpleQueue = queue.SimpleQueue()
        self.queued_bytes = 0
        self.dropped = 0
        self.error = ""
        self.thread: threading.Thread | None = None


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__("recorder")
        self.config = c = declare_config(self, RecorderConfig)
        self._root = Path(c.output_dir).resolve()
        self._options = WriterOptions(c.compression, c.chunk_size, c.flush_period)
        self._wanted = [self.resolve_topic_name(t) for t in c.topics]
        self._types: dict[str, str] = {}
        self._qos: dict[str, list] = {}
        self._counts = {t: 0 for t in self._wanted}
        self._episode: _Episode | None = None
        self._lock = threading.Lock()
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self.create_service(StartEpisode, "~/start_episode", self._on_start)
        self.create_service(StopEpisode, "~/stop_episode", self._on_stop)
        self.create_timer(0.2, self._discover)
        self.create_timer(c.diagnostics_period, self._report)
        self.get_logger().info(f"recording {len(self._wanted)} topics into {self._root}")

    def _discover(self) -> None:
        for name, type_names in self.get_topic_names_and_types():
            if name not in self._counts or name in self._types or not type_names:
                continue
            offered = [i.qos_profile for i in self.get_publishers_info_by_topic(name)]
            if not offered:
                continue
            profile = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=_SUBSCRIPTION_DEPTH,
                reliability=offered[0].reliability,
                durability=offered[0].durability,
            )
            self._types[name], self._qos[name] = type_names[0], qos_dicts(offered)
            self.create_subscription(
                message_class(type_names[0]),
                name,
                lambda data, info, n=name: self._on_message(n, data, info),
                profile,
                raw=True,
            )
            self.get_logger().info(
                f"subscribed to {name} [{type_names[0]}, {profile.reliability.name.lower()}]"
            )
            with self._lock:
                if self._episode is not None:
                    self._episode.writer.add_topic(name, self._types[name], self._qos[name])

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        self._counts[topic] += 1
        episode = self._episode
        if episode is None:
            return
        if episode.queued_bytes > self.config.queue_limit_mb * 2**20:
            episode.dropped += 1
            if episode.dropped == 1 or episode.dropped % 100 == 0:
                self.get_logger().error(f"disk too slow: {episode.dropped} messages dropped")
            return
        episode.queued_bytes += len(data)
        episode.queue.put((topic, info["received_timestamp"], data, info["source_timestamp"]))

    def _drain(self, episode: _Episode) -> None:
        while True:
            item = episode.queue.get()
            if item is None:
                return
            topic, received, data, sent = item
            episode.queued_bytes -= len(data)
            if episode.error:
                continue
            try:
                episode.writer.write(topic, received, data, sent)
            except AudioVlaError as e:
                episode.error = str(e)
                self.get_logger().error(f"{e}; stopping the episode")

    def _on_start(self, request: StartEpisode.Request, response: StartEpisode.Response):
        with self._lock:
            if self._episode is not None:
                response.accepted, response.episode_id = False, self._episode.episode_id
                response.message = f"episode {self._episode.episode_id} is still recording"
                return response
            free_gb = shutil.disk_usage(self._nearest_existing(self._root)).free / 1e9
            if free_gb < self.config.min_free_gb:
                response.accepted = False
                response.message = (
                    f"only {free_gb:.1f} GB free in {self._root} "
                    f"(minimum {self.config.min_free_gb:g} GB)"
                )
                return response
            try:
                folder = episode_folder(self._root, request.task, datetime.now())
                metadata = {
                    "audio_vla.task": request.task,
                    "audio_vla.instruction": request.instruction,
                    "audio_vla.operator": request.operator_name,
                    "audio_vla.episode_id": folder.name,
                    "audio_vla.method": self.config.method,
                    "audio_vla.condition": self.config.condition,
                    "audio_vla.started": datetime.now().isoformat(timespec="milliseconds"),
                }
                writer = EpisodeWriter(folder, metadata, self._options)
                writer.open()
                for name, type_name in self._types.items():
                    writer.add_topic(name, type_name, self._qos[name])
            except AudioVlaError as e:
                response.accepted, response.message = False, str(e)
                return response
            episode = _Episode(writer, folder.name)
            episode.thread = threading.Thread(target=self._drain, args=(episode,), daemon=True)
            episode.thread.start()
            self._episode = episode
        missing = [t for t in self._wanted if t not in self._types]
        note = f"; not (yet) published: {', '.join(missing)}" if missing else ""
        self.get_logger().info(f"episode {folder.name} started{note}")
        response.accepted, response.episode_id, response.message = True, folder.name, str(folder)
        return response

    def _on_stop(self, request: StopEpisode.Request, response: StopEpisode.Response):
        result = self._finish(
            {"audio_vla.success": str(request.success).lower(), "audio_vla.notes": request.notes}
        )
        if result is None:
            response.accepted, response.message = False, "no episode is recording"
        else:
            response.accepted, (response.episode_id, response.message) = True, result
        return response

    def _finish(self, custom: dict[str, str]) -> tuple[str, str] | None:
        with self._lock:
            episode, self._episode = self._episode, None
        if episode is None:
            return None
        episode.queue.put(None)
        episode.thread.join()
        custom = {**custom, "audio_vla.stopped": datetime.now().isoformat(timespec="milliseconds")}
        if episode.error:
            custom["audio_vla.error"] = episode.error
        if episode.dropped:
            custom["audio_vla.dropped_messages"] = str(episode.dropped)
        try:
            summary = episode.writer.close(custom)
        except AudioVlaError as e:
            episode.writer.abandon()
            self.get_logger().error(str(e))
            return episode.episode_id, str(e)
        counts = ", ".join(f"{t.name} {t.count}" for t in summary.topics)
        message = f"{episode.writer.folder}: {summary.message_count} messages ({counts})"
        if episode.error:
            message = f"{episode.error}; kept {message}"
        self.get_logger().info(f"episode {episode.episode_id} stopped: {message}")
        return episode.episode_id, message

    def _report(self) -> None:
        episode = self._episode
        values = {f"count {t}": str(n) for t, n in self._counts.items()}
        state, level = "idle", diagnostics.OK
        if episode is not None:
            state = f"recording {episode.episode_id}"
            values.update(
                queued_mb=f"{episode.queued_bytes / 2**20:.1f}",
                dropped=str(episode.dropped),
                written_mb=f"{episode.writer.bytes_written / 2**20:.1f}",
            )
            free_gb = shutil.disk_usage(episode.writer.folder).free / 1e9
            values["free_gb"] = f"{free_gb:.2f}"
            if free_gb < self.config.min_free_gb and not episode.error:
                episode.error = str(DiskFullError(f"only {free_gb:.2f} GB left in {self._root}"))
            if episode.error:
                self.get_logger().error(f"{episode.error}; stopping episode {episode.episode_id}")
                self._finish({"audio_vla.success": "false"})
                state, level = f"stopped: {episode.error}", diagnostics.ERROR
            elif episode.dropped:
                level = diagnostics.WARN
        status = diagnostics.status(level, f"{self.get_name()}: recorder", state, values)
        self._diag.publish(diagnostics.array(self, status))

    @staticmethod
    def _nearest_existing(path: Path) -> Path:
        while not path.exists():
            path = path.parent
        return path

    def destroy_node(self) -> None:
        if self._episode is not None:
            self._finish({"audio_vla.success": "false", "audio_vla.notes": "recorder shut down"})
        super().destroy_node()


main = node_main(RecorderNode)
