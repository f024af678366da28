"""recorder_node: records the configured topics, serialized, one MCAP bag per episode.

Subscriptions are made as soon as a topic appears in the graph, with the reliability and
durability its publishers offer (a reliable subscription to a best-effort publisher would get
nothing) and a deep queue. Messages are taken serialized, in batches, on a receiver thread
(`ros.receiver`), and handed to a writer thread, so neither the executor nor the receiver waits
for the disk. Episodes start and stop through `~/start_episode` and `~/stop_episode`; a full
disk stops the episode and keeps what was written. When a TCR node is in the graph, its episode
follows the recorder's and the final score goes into the bag and its metadata.
"""

from __future__ import annotations

import queue
import shutil
import threading
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import NamedTuple

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.serialization import deserialize_message

from audio_vla_core import validation
from audio_vla_core.errors import AudioVlaError
from audio_vla_core.recording.episodes import check_task, episode_folder
from audio_vla_core.recording.errors import DiskFullError
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.writer import EpisodeWriter, WriterOptions
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.message_types import message_class
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.receiver import Received, SerializedReceiver
from audio_vla_core.ros.runtime import node_main
from audio_vla_msgs.msg import TcrScore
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
    # A new MCAP file every this many seconds (0: one file), so memory stays flat however long
    # the episode (the writer holds each file's chunk index until the file ends).
    split_duration: float = 300.0
    # CRC32 of every chunk, as MCAP's own writer stores by default: `bag check`, `bag recover`
    # and the dataset find a damaged chunk by it (about 3 % of a core at 56 MB/s).
    chunk_crc: bool = True
    # The episode is refused below this, and stopped if the disk gets this full while recording.
    min_free_gb: float = 1.0
    # Messages waiting for the disk beyond this many MB are dropped, counted and logged. 320 MB
    # is about 6 s of two raw cameras; the recorder itself holds 100-150 MB besides.
    queue_limit_mb: int = 320
    diagnostics_period: float = 1.0
    # Stored with every episode for `audio-vla report`: who acted (teleop, audio-vla, vla, ...)
    # and whether the setting was seen in training ("seen" / "unseen" / "").
    method: str = "teleop"
    condition: str = ""
    # Take messages on the recorder's own thread, in batches (False: one executor callback
    # per message, as any rclpy node does; several times the CPU).
    receive_thread: bool = True
    # The TCR node whose episodes follow the recorder's (its start_episode, stop_episode and
    # score); "" = none. Without one in the graph an episode is recorded unscored (logged).
    tcr_node: str = "/tcr"
    # Seconds to wait for each TCR service answer, and for the final score after the stop.
    tcr_timeout: float = 2.0

    def __post_init__(self) -> None:
        if not self.topics:
            raise ValueError("parameter 'topics' lists nothing to record")
        validation.check_topics("topics", self.topics)
        validation.check_names("topics", self.topics)
        validation.check_name("output_dir", self.output_dir)
        validation.check_positive("chunk_size", self.chunk_size, 2**30)  # 1 GiB, held in memory
        validation.check_period("flush_period", self.flush_period)
        validation.check_range("split_duration", self.split_duration, 0,
                               validation.MAX_SECONDS)
        validation.check_range("min_free_gb", self.min_free_gb, 0, 10**6)  # a petabyte
        validation.check_range("queue_limit_mb", self.queue_limit_mb, 0, 2**20)  # 1 TiB of RAM
        validation.check_period("diagnostics_period", self.diagnostics_period)
        if self.tcr_node:
            validation.check_topic("tcr_node", self.tcr_node)
        validation.check_period("tcr_timeout", self.tcr_timeout)
        self.writer_options()  # validates

    def writer_options(self) -> WriterOptions:
        return WriterOptions(compression=self.compression, chunk_size=self.chunk_size,
                             flush_period_s=self.flush_period, chunk_crcs=self.chunk_crc,
                             split_duration_s=self.split_duration)


class _NewTopic(NamedTuple):
    """A topic that appeared during an episode, declared to its writer in message order."""

    name: str
    type_name: str
    qos: list


class _Episode:
    def __init__(self, writer: EpisodeWriter, episode_id: str, start_ns: int) -> None:
        self.writer = writer
        self.episode_id = episode_id
        self.start_ns = start_ns  # messages received before this belong to no episode
        self.queue: queue.SimpleQueue = queue.SimpleQueue()  # Received lists, _NewTopic, None
        self.bytes_in = 0  # counted by the receiver's thread only
        self.bytes_out = 0  # and this by the writer's
        self.dropped = 0
        self.error = ""
        self.thread: threading.Thread | None = None
        self.stopping = False
        self.tcr_id = ""  # the TCR node's id for this episode ("": not scored)
        self.tcr_note = ""  # why not
        self.tcr_score: TcrScore | None = None  # its final score, once recorded

    @property
    def queued_bytes(self) -> int:
        return self.bytes_in - self.bytes_out


class _Pause:
    """Awaiting it hands control back to the executor once; the coroutine resumes on the
    executor's next turn (its next event, or its spin timeout)."""

    def __await__(self):
        yield


def score_metadata(score: TcrScore) -> dict[str, str]:
    """The final TCR as episode metadata (``custom_data`` strings)."""
    return {
        "audio_vla.tcr": f"{score.tcr:.4f}",
        "audio_vla.tcr_success": str(bool(score.success)).lower(),
        "audio_vla.tcr_progress": f"{score.progress:g}",
        "audio_vla.tcr_target": f"{score.target:g}",
        "audio_vla.tcr_task": score.task,
    }


class TcrLink:
    """The recorder's side of tcr_node: its episode starts and stops with the recorder's, and
    its final score (published on ``<tcr_node>/score`` before the stop is answered, but a topic
    and a service answer may arrive in either order) is awaited in the recorded stream before
    the bag closes. Calls are awaited on the executor, never blocking it."""

    def __init__(self, node: Node, namespace: str, timeout: float) -> None:
        self._timeout = timeout
        self.start_name = f"{namespace}/start_episode"
        self.score_topic = node.resolve_topic_name(f"{namespace}/score")
        # Their own group: the answers are taken while a recorder service awaits them.
        group = MutuallyExclusiveCallbackGroup()
        self._start = node.create_client(StartEpisode, self.start_name, callback_group=group)
        self._stop = node.create_client(
            StopEpisode, f"{namespace}/stop_episode", callback_group=group
        )

    async def start(self, request: StartEpisode.Request) -> tuple[str, str]:
        """(the TCR episode id, "") or ("", why the episode is not scored)."""
        if not self._start.service_is_ready():
            return "", f"no TCR node ({self.start_name} is not offered)"
        forwarded = StartEpisode.Request(
            task=request.task, instruction=request.instruction, operator_name=request.operator_name
        )
        answer = await self._call(self._start, forwarded)
        if answer is None:
            # It may have started one whose answer was lost: end it, or it refuses the next.
            self.stop_unscored("its start was not answered in time")
            return "", f"{self.start_name} did not answer within {self._timeout:g} s"
        if not answer.accepted:
            return "", f"TCR refused the episode: {answer.message}"
        return answer.episode_id, ""

    async def stop(self, episode: _Episode, success: bool, notes: str) -> dict[str, str]:
        """Stop the TCR episode and wait for its final score: the metadata to store."""
        custom = {"audio_vla.tcr_episode_id": episode.tcr_id}
        answer = await self._call(self._stop, StopEpisode.Request(success=success, notes=notes))
        if answer is None or not answer.accepted:
            why = "no answer" if answer is None else f"refused: {answer.message}"
            return {**custom, "audio_vla.tcr_note": f"TCR stop {why}"}
        custom["audio_vla.tcr_summary"] = answer.message
        deadline = time.monotonic() + self._timeout
        while episode.tcr_score is None and time.monotonic() < deadline:
            await _Pause()
        if episode.tcr_score is None:
            note = f"no final score on {self.score_topic} within {self._timeout:g} s"
            return {**custom, "audio_vla.tcr_note": note}
        return {**custom, **score_metadata(episode.tcr_score)}

    def stop_unscored(self, notes: str) -> None:
        """End the TCR episode without waiting (the recorder stops on an error, or exits)."""
        if self._stop.service_is_ready():
            self._stop.call_async(StopEpisode.Request(success=False, notes=notes))

    async def _call(self, client, request):
        future = client.call_async(request)
        deadline = time.monotonic() + self._timeout
        while not future.done():
            if time.monotonic() > deadline:
                client.remove_pending_request(future)
                return None
            await _Pause()
        return future.result()


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__("recorder")
        self.config = c = declare_config(self, RecorderConfig)
        self._root = Path(c.output_dir).resolve()
        self._options = c.writer_options()
        self._wanted = [self.resolve_topic_name(t) for t in c.topics]
        self._tcr = TcrLink(self, c.tcr_node, c.tcr_timeout) if c.tcr_node else None
        if self._tcr is not None and self._tcr.score_topic not in self._wanted:
            self._wanted.append(self._tcr.score_topic)  # the report reads the score from the bag
        self._types: dict[str, str] = {}
        self._qos: dict[str, list] = {}
        self._counts = {t: 0 for t in self._wanted}
        self._episode: _Episode | None = None
        self._starting = False
        self._lock = threading.Lock()  # start / stop
        self._handover = threading.Lock()  # the receiver's batches vs. closing an episode
        self._receiver = SerializedReceiver(self, self._on_batch, threaded=c.receive_thread)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        # One group for both: a stop waits for a start in progress (which may await the TCR
        # node), while timers go on in the default group.
        episodes = MutuallyExclusiveCallbackGroup()
        self.create_service(
            StartEpisode, "~/start_episode", self._on_start, callback_group=episodes
        )
        self.create_service(StopEpisode, "~/stop_episode", self._on_stop, callback_group=episodes)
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
            with self._handover:  # declared to the episode's writer before its first message
                if self._episode is not None:
                    self._episode.queue.put(_NewTopic(name, type_names[0], self._qos[name]))
            self._receiver.subscribe(message_class(type_names[0]), name, profile)
            self.get_logger().info(
                f"subscribed to {name} [{type_names[0]}, {profile.reliability.name.lower()}]"
            )

    def _on_batch(self, batch: list[Received]) -> None:
        """Runs on the receiver's thread: count, and queue the episode's messages for the disk."""
        counts = self._counts
        for message in batch:
            counts[message.topic] += 1
        with self._handover:
            episode = self._episode
            if episode is None:
                return
            # What the middleware received before the episode began is not part of it.
            start = episode.start_ns
            batch = [m for m in batch if m.received_ns >= start]
            size = sum(len(m.data) for m in batch)
            if episode.queued_bytes + size > self.config.queue_limit_mb * 2**20:
                batch, size = self._drop_over_limit(episode, batch)
            if batch:
                episode.bytes_in += size
                episode.queue.put(batch)
                if episode.tcr_id and episode.tcr_score is None:
                    self._watch_score(episode, batch)

    def _watch_score(self, episode: _Episode, batch: list[Received]) -> None:
        for message in batch:
            if message.topic != self._tcr.score_topic:
                continue
            try:
                score = deserialize_message(message.data, TcrScore)
            except Exception as e:  # noqa: BLE001 - recorded as it came; only the score is lost
                self.get_logger().warning(f"unreadable {message.topic} message: {e}")
                continue
            if score.episode_id == episode.tcr_id:
                episode.tcr_score = score

    def _drop_over_limit(
        self, episode: _Episode, batch: list[Received]
    ) -> tuple[list[Received], int]:
        limit, queued = self.config.queue_limit_mb * 2**20, episode.queued_bytes
        kept: list[Received] = []
        for message in batch:
            if queued > limit:
                episode.dropped += 1
                if episode.dropped == 1 or episode.dropped % 100 == 0:
                    self.get_logger().error(f"disk too slow: {episode.dropped} messages dropped")
                continue
            queued += len(message.data)
            kept.append(message)
        return kept, queued - episode.queued_bytes

    def _drain(self, episode: _Episode) -> None:
        """The writer thread: the only one using the episode's writer until it closes."""
        writer = episode.writer
        while (item := episode.queue.get()) is not None:
            if not isinstance(item, _NewTopic):
                episode.bytes_out += sum(len(m.data) for m in item)
            if episode.error:
                continue
            try:
                if isinstance(item, _NewTopic):
                    writer.add_topic(*item)
                    continue
                for topic, received, data, sent in item:
                    writer.write(topic, received, data, sent)
            except Exception as e:  # noqa: BLE001 - any failure ends the episode, keeping its bag
                episode.error = str(e) if isinstance(e, AudioVlaError) else f"writer failed: {e!r}"
                self.get_logger().error(f"{episode.error}; stopping the episode")

    async def _on_start(self, request: StartEpisode.Request, response: StartEpisode.Response):
        start_ns = time.time_ns()
        refusal = self._refuse_start(request)
        if refusal:
            response.accepted, response.message = False, refusal
            if self._episode is not None:
                response.episode_id = self._episode.episode_id
            return response
        self._starting = True
        try:
            tcr_id, tcr_note = await self._tcr.start(request) if self._tcr else ("", "")
            try:
                episode = self._open(request, start_ns, tcr_id, tcr_note)
            except AudioVlaError as e:
                if tcr_id:
                    self._tcr.stop_unscored(f"recorder could not start: {e}")
                response.accepted, response.message = False, str(e)
                return response
        finally:
            self._starting = False
        missing = [t for t in self._wanted if t not in self._types]
        notes = [f"not (yet) published: {', '.join(missing)}"] if missing else []
        notes.append(f"TCR episode {tcr_id}" if tcr_id else f"not scored: {tcr_note}")
        self.get_logger().info(f"episode {episode.episode_id} started; {'; '.join(notes)}")
        response.accepted, response.episode_id = True, episode.episode_id
        response.message = str(episode.writer.folder)
        return response

    def _refuse_start(self, request: StartEpisode.Request) -> str:
        """Why an episode cannot start now ("" if it can)."""
        if self._episode is not None:
            return f"episode {self._episode.episode_id} is still recording"
        if self._starting:
            return "another episode is starting"
        free_gb = shutil.disk_usage(self._nearest_existing(self._root)).free / 1e9
        if free_gb < self.config.min_free_gb:
            return (
                f"only {free_gb:.1f} GB free in {self._root} "
                f"(minimum {self.config.min_free_gb:g} GB)"
            )
        try:
            check_task(request.task)
        except AudioVlaError as e:
            return str(e)
        return ""

    def _open(
        self, request: StartEpisode.Request, start_ns: int, tcr_id: str, tcr_note: str
    ) -> _Episode:
        folder = episode_folder(self._root, request.task, datetime.now())
        metadata = {
            "audio_vla.task": request.task,
            "audio_vla.instruction": request.instruction,
            "audio_vla.operator": request.operator_name,
            "audio_vla.episode_id": folder.name,
            "audio_vla.method": self.config.method,
            "audio_vla.condition": self.config.condition,
            "audio_vla.started": datetime.fromtimestamp(start_ns / 1e9).isoformat(
                timespec="milliseconds"
            ),
        }
        if tcr_id:
            metadata["audio_vla.tcr_episode_id"] = tcr_id
        writer = EpisodeWriter(folder, metadata, self._options)
        writer.open()
        for name, type_name in self._types.items():
            writer.add_topic(name, type_name, self._qos[name])
        episode = _Episode(writer, folder.name, start_ns)
        episode.tcr_id, episode.tcr_note = tcr_id, tcr_note
        episode.thread = threading.Thread(target=self._drain, args=(episode,), daemon=True)
        episode.thread.start()
        with self._handover:
            self._episode = episode
        return episode

    async def _on_stop(self, request: StopEpisode.Request, response: StopEpisode.Response):
        episode = self._episode
        if episode is None or episode.stopping:
            response.accepted = False
            response.message = "no episode is recording" if episode is None else "stopping"
            return response
        episode.stopping = True
        custom = {
            "audio_vla.success": str(request.success).lower(),
            "audio_vla.notes": request.notes,
        }
        if episode.tcr_id:
            custom.update(await self._tcr.stop(episode, request.success, request.notes))
        elif episode.tcr_note:
            custom["audio_vla.tcr_note"] = episode.tcr_note
        result = self._finish(custom)
        if result is None:  # stopped meanwhile (disk full)
            response.accepted, response.message = False, "no episode is recording"
        else:
            response.accepted, (response.episode_id, response.message) = True, result
            if "audio_vla.tcr" in custom:
                response.message += f"; TCR {custom['audio_vla.tcr']}"
        return response

    def _finish(self, custom: dict[str, str]) -> tuple[str, str] | None:
        with self._lock:
            if self._episode is None:
                return None
            self._receiver.flush()  # what arrived until now belongs to the episode
            with self._handover:
                episode, self._episode = self._episode, None
        if episode.tcr_id and "audio_vla.tcr_episode_id" not in custom:
            # Stopped without the stop service (an error, or the recorder exits): end the TCR
            # episode too, unscored.
            self._tcr.stop_unscored(custom.get("audio_vla.notes", "recording stopped"))
            custom = {
                **custom,
                "audio_vla.tcr_episode_id": episode.tcr_id,
                "audio_vla.tcr_note": "recording stopped early; not scored",
            }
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
                tcr_episode=episode.tcr_id or f"none ({episode.tcr_note})",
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
        self._receiver.close()
        super().destroy_node()


main = node_main(RecorderNode)
