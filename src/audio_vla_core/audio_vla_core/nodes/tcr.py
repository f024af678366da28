"""tcr_node: scores episodes with the Task Completion Rate (``audio_vla_core.tcr.scoring``).

Between ``~/start_episode`` and ``~/stop_episode`` (audio_vla_msgs/srv/StartEpisode and
StopEpisode; /tcr/... with the default node name) the task's scorer is fed whiteboard camera
frames (EAWM, at most ``max_image_rate`` per second, the rest skipped) or scale readings (S5GO).
The score so far is published every ``live_period`` on ``~/score/live``; the final one, once, on
``~/score`` (/tcr/score) when the episode stops. ``~/score`` is RELIABLE + TRANSIENT_LOCAL, so a
recorder that subscribes late, or reconnects, still receives the last final scores.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime

import cv2
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image

from audio_vla_core import validation
from audio_vla_core.errors import AudioVlaError
from audio_vla_core.nodes.scale import READINGS
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.conversions import msg_to_image
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_core.tcr.scoring import EpisodeScorer, Score, TaskConfig, get_task
from audio_vla_msgs.msg import ScaleReading, TcrScore
from audio_vla_msgs.srv import StartEpisode, StopEpisode

FINAL_ACK_TIMEOUT_S = 1.0  # acks follow the writers' 100 ms heartbeat (fastdds_localhost.xml)

# Image encodings the whiteboard scorer accepts, as conversions to RGB.
TO_RGB: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "rgb8": lambda image: image,
    "bgr8": lambda image: image[..., ::-1],
}


@dataclass(frozen=True)
class TcrConfig(TaskConfig):
    """Parameters of tcr_node: every task's settings plus where its observations come from."""

    image_topic: str = "/cameras/third_person/image_raw"
    scale_topic: str = "/scale/reading"
    # Whiteboard frames scored per second at most (each takes 10-20 ms); others are skipped.
    max_image_rate: float = 5.0
    live_period: float = 0.5
    diagnostics_period: float = 1.0
    # Start scoring this task at once and stop when the node stops, for unattended runs with no
    # recorder to call the services (the workcell demo); "" = wait for ~/start_episode.
    autostart_task: str = ""

    def __post_init__(self) -> None:
        super().__post_init__()
        validation.check_topic("image_topic", self.image_topic)
        validation.check_topic("scale_topic", self.scale_topic)
        validation.check_positive("max_image_rate", self.max_image_rate, validation.MAX_RATE_HZ)
        validation.check_period("live_period", self.live_period)
        validation.check_period("diagnostics_period", self.diagnostics_period)


@dataclass
class Episode:
    episode_id: str
    scorer: EpisodeScorer
    frames: int = 0
    skipped: int = 0
    rejected: int = 0
    readings: int = 0
    busy_s: float = 0.0
    error: str = ""


def new_episode_id(task: str) -> str:
    """Sortable, unique without coordination: ``20260101-120000-eawm-1a2b``."""
    return f"{datetime.now():%Y%m%d-%H%M%S}-{task.lower()}-{secrets.token_hex(2)}"


class TcrNode(Node):
    def __init__(self) -> None:
        super().__init__("tcr")
        self.config = c = declare_config(self, TcrConfig)
        self._final = self.create_publisher(TcrScore, "~/score", qos.TCR_FINAL)
        self._live = self.create_publisher(TcrScore, "~/score/live", qos.TCR_LIVE)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        # Serialized: a skipped frame costs no conversion to a Python message.
        self.create_subscription(Image, c.image_topic, self._on_image, qos.IMAGE, raw=True)
        self.create_subscription(ScaleReading, c.scale_topic, self._on_scale, READINGS)
        self.create_service(StartEpisode, "~/start_episode", self._start)
        self.create_service(StopEpisode, "~/stop_episode", self._stop)
        self.create_timer(c.live_period, self._publish_live)
        self.create_timer(c.diagnostics_period, self._report)
        self._inputs = {"image": c.image_topic, "scale": c.scale_topic}  # by scorer source
        self._episode: Episode | None = None
        self._last_frame = 0.0
        self._last_score: Score | None = None
        self.get_logger().info(
            f"ready: EAWM from '{c.image_topic}', S5GO from '{c.scale_topic}'; final scores on "
            f"'{self._final.topic_name}'"
        )
        if c.autostart_task:
            started = self._start(StartEpisode.Request(task=c.autostart_task),
                                  StartEpisode.Response())
            if not started.accepted:
                raise AudioVlaError(f"autostart_task: {started.message}")

    def _start(
        self, request: StartEpisode.Request, response: StartEpisode.Response
    ) -> StartEpisode.Response:
        if self._episode is not None:
            response.accepted = False
            response.episode_id = self._episode.episode_id
            response.message = f"episode {self._episode.episode_id} is running; stop it first"
            return response
        try:
            task = get_task(request.task)
        except ValueError as e:
            response.accepted, response.message = False, str(e)
            return response
        self._episode = Episode(new_episode_id(task.name), task.scorer(task.name, self.config))
        self._last_score = None
        response.accepted, response.episode_id = True, self._episode.episode_id
        response.message = (
            f"scoring {task.name} ({task.description}) from {self._inputs[task.scorer.source]}"
        )
        self.get_logger().info(
            f"episode {response.episode_id}: {response.message}; instruction "
            f"{request.instruction!r}, operator {request.operator_name or '-'}"
        )
        return response

    def _stop(
        self, request: StopEpisode.Request, response: StopEpisode.Response
    ) -> StopEpisode.Response:
        episode = self._episode
        if episode is None:
            response.accepted, response.message = False, "no episode is running"
            return response
        score = self._finish(episode)
        response.accepted, response.episode_id = True, episode.episode_id
        response.message = (
            f"{score.summary()}; operator says {'success' if request.success else 'no success'}"
        )
        self.get_logger().info(
            f"episode {episode.episode_id} final: {response.message}"
            + (f"; notes: {request.notes}" if request.notes else "")
        )
        return response

    def _finish(self, episode: Episode) -> Score:
        """End ``episode`` and publish its final score."""
        self._episode = None
        score = episode.scorer.score()
        self._final.publish(self._to_msg(score, episode.episode_id))
        self._last_score = score
        return score

    def destroy_node(self) -> None:
        if self._episode is not None and self.config.autostart_task:
            episode = self._episode
            self.get_logger().info(f"episode {episode.episode_id} final: "
                                   f"{self._finish(episode).summary()}")
            # Reliable delivery needs the writer: leaving at once, the score can be lost.
            if not self._final.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT_S)):
                self.get_logger().warn(
                    f"the final score was not acknowledged within {FINAL_ACK_TIMEOUT_S:g} s; "
                    "a subscriber may have missed it")
        super().destroy_node()

    def _on_image(self, data: bytes) -> None:
        episode = self._episode
        if episode is None or episode.scorer.source != "image":
            return
        now = time.monotonic()
        if now - self._last_frame < 1.0 / self.config.max_image_rate:
            episode.skipped += 1
            return
        self._last_frame = now
        msg = deserialize_message(data, Image)
        convert = TO_RGB.get(msg.encoding)
        try:
            if convert is None:
                raise AudioVlaError(
                    f"image encoding {msg.encoding!r} carries no marker colours; "
                    f"expected one of {', '.join(TO_RGB)}"
                )
            episode.scorer.update(convert(msg_to_image(msg)))
        except (AudioVlaError, ValueError, cv2.error) as e:  # a frame's fault, not the node's
            episode.rejected += 1
            episode.error = str(e)
            self.get_logger().warning(
                f"frame not scored ({episode.rejected} so far): {e}", throttle_duration_sec=5.0
            )
            return
        episode.frames += 1
        episode.busy_s += time.monotonic() - now

    def _on_scale(self, msg: ScaleReading) -> None:
        episode = self._episode
        if episode is not None and episode.scorer.source == "scale":
            episode.scorer.update(msg)
            episode.readings += 1

    def _publish_live(self) -> None:
        if self._episode is not None:
            self._last_score = self._episode.scorer.score()
            self._live.publish(self._to_msg(self._last_score, self._episode.episode_id))

    def _to_msg(self, score: Score, episode_id: str) -> TcrScore:
        msg = TcrScore(
            task=score.task,
            episode_id=episode_id,
            progress=float(score.progress),
            target=float(score.target),
            tcr=score.tcr,
            success=score.success,
        )
        msg.header.stamp = self.get_clock().now().to_msg()
        return msg

    def _report(self) -> None:
        episode = self._episode
        values = {"state": "scoring" if episode else "idle"}
        level, message = diagnostics.OK, values["state"]
        if episode is not None:
            values.update(
                episode_id=episode.episode_id,
                frames_scored=str(episode.frames),
                frames_skipped=str(episode.skipped),
                frames_rejected=str(episode.rejected),
                scale_readings=str(episode.readings),
                ms_per_frame=f"{1e3 * episode.busy_s / max(episode.frames, 1):.1f}",
            )
            if episode.error:
                level, message = diagnostics.WARN, episode.error
        if self._last_score is not None:
            values.update(task=self._last_score.task, tcr=f"{self._last_score.tcr:.3f}",
                          note=self._last_score.note)
        name = f"{self.get_fully_qualified_name()}: TCR scorer"
        self._diag.publish(
            diagnostics.array(self, diagnostics.status(level, name, message, values, "tcr"))
        )


main = node_main(TcrNode)
