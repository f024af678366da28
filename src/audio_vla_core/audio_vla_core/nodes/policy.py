"""policy_node: cameras + contact audio + joint states -> Audio-VLA -> 25 Hz action chunks.

A 25 Hz timer assembles one observation per tick and, every `replan_every` ticks, hands it to
an inference worker, so the forward pass overlaps the arm executing the previous chunk. Stale
or missing inputs mean no chunk, with the reason in the log and on /diagnostics.
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from audio_vla_core.errors import ConfigError
from audio_vla_core.policy.assembly import AgeLimits, Assembled, ObservationAssembler, Refused
from audio_vla_core.policy.config import PolicyConfig
from audio_vla_core.policy.grid import TickGrid
from audio_vla_core.policy.model_input import (
    arrived_image,
    model_observation,
    training_image_size,
)
from audio_vla_core.policy.worker import InferenceWorker
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.conversions import chunk_to_msg, msg_to_audio, msg_to_image
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_msgs.msg import AudioChunk


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class PolicyNode(Node):
    def __init__(self) -> None:
        super().__init__("policy")
        self.config = c = declare_config(self, PolicyConfig)
        import torch

        from audio_vla_core.model.policy import Policy

        if c.device == "cpu":
            torch.set_num_threads(c.cpu_threads)
        self.policy = Policy.from_checkpoint(c.checkpoint, c.device)
        m = self.policy.config
        cameras = tuple(m.vision.cameras)
        if len(c.camera_topics) != len(cameras):
            raise ConfigError(
                f"the model has cameras {list(cameras)}; camera_topics lists "
                f"{len(c.camera_topics)} topics"
            )
        self.instruction = c.instruction
        self.assembler = ObservationAssembler(
            cameras,
            m.audio.sample_rate,
            m.audio.channels,
            m.audio.samples,
            AgeLimits(c.image_max_age, c.audio_max_age, c.joints_max_age),
        )
        self._index = {name: i for i, name in enumerate(c.joint_names)}
        self._image_size = training_image_size(m)
        for camera, topic in zip(cameras, c.camera_topics, strict=True):
            self.create_subscription(
                Image,
                topic,
                lambda msg, cam=camera: self.assembler.add_image(
                    cam, stamp_ns(msg), arrived_image(msg_to_image(msg), self._image_size)
                ),
                qos.IMAGE,
            )
        self.create_subscription(AudioChunk, c.audio_topic, self._on_audio, qos.AUDIO)
        self.create_subscription(JointState, c.joint_topic, self._on_joints, qos.AUDIO)
        self.create_subscription(String, "~/instruction", self._on_instruction, 10)
        self.add_on_set_parameters_callback(self._on_parameters)
        self._pub = self.create_publisher(JointTrajectory, c.chunk_topic, 10)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self.create_service(Trigger, "~/start", lambda _, r: self._set_running(True, r))
        self.create_service(Trigger, "~/stop", lambda _, r: self._set_running(False, r))
        self._latencies: deque[float] = deque(maxlen=200)
        self._ages: deque[float] = deque(maxlen=200)
        self._chunks: deque[float] = deque(maxlen=100)
        self._refusals = 0
        self._waiting = 0  # ticks before the first complete observation: start-up, not refusals
        self._acted = False
        self._last_reasons: list[str] = []
        self._error = ""
        self._tick = 0
        self._grid = TickGrid(round(1e9 / c.rate_hz))
        if c.warmup:
            self._warm_up()
        self.running = c.autostart and bool(self.instruction)
        self._worker = InferenceWorker(self._predict, self._publish_chunk, self._on_inference_error)
        self.create_timer(1.0 / c.rate_hz, self._on_tick)
        self.create_timer(1.0, self._report)
        self.get_logger().info(
            f"policy '{m.name}' from {c.checkpoint} on {c.device}, replanning every "
            f"{c.replan_every} ticks at {c.rate_hz:g} Hz; "
            + ("running" if self.running else "waiting for an instruction / ~/start")
        )

    # -- inputs --------------------------------------------------------------------------------
    def _on_audio(self, msg: AudioChunk) -> None:
        sr = self.policy.config.audio.sample_rate
        if msg.sample_rate != sr:
            self._error = f"audio at {msg.sample_rate} Hz, the model wants {sr} Hz"
            return
        self.assembler.add_audio(msg.first_frame, stamp_ns(msg), msg_to_audio(msg))

    def _on_joints(self, msg: JointState) -> None:
        try:
            proprio = np.array(
                [msg.position[self._index_of(n, msg)] for n in self.config.joint_names],
                dtype=np.float32,
            )
        except ValueError as e:
            self._error = str(e)
            return
        self.assembler.add_joints(stamp_ns(msg), proprio)

    def _index_of(self, name: str, msg: JointState) -> int:
        try:
            return list(msg.name).index(name)
        except ValueError:
            raise ValueError(f"joint state has no '{name}' (has {list(msg.name)})") from None

    def _on_instruction(self, msg: String) -> None:
        self.instruction = msg.data
        self.get_logger().info(f"instruction: {msg.data!r}")

    def _on_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "instruction":
                self.instruction = str(p.value)
                self.get_logger().info(f"instruction: {self.instruction!r}")
        return SetParametersResult(successful=True)

    def _set_running(self, running: bool, response: Trigger.Response) -> Trigger.Response:
        if running and not self.instruction:
            response.success, response.message = False, "no instruction set"
            return response
        self.running = running
        response.success, response.message = True, "running" if running else "stopped"
        self.get_logger().info(response.message)
        return response

    # -- the tick ------------------------------------------------------------------------------
    def _on_tick(self) -> None:
        if not self.running:
            return
        self._tick += 1
        if (self._tick - 1) % self.config.replan_every:
            return
        now = self._grid.at(self.get_clock().now().nanoseconds)
        result = self.assembler.assemble(now)
        if isinstance(result, Refused):
            if self._acted:
                self._refusals += 1
            else:
                self._waiting += 1
            if result.reasons != self._last_reasons:
                self.get_logger().warn(("no chunk: " if self._acted else "waiting for inputs: ")
                                       + "; ".join(result.reasons))
            self._last_reasons = result.reasons
            return
        if self._last_reasons:
            self.get_logger().info("inputs fresh again" if self._acted else "all inputs fresh")
        self._acted = True
        self._last_reasons = []
        self._ages.append(max(result.ages_s.values()))
        self._worker.submit((result, self.instruction))

    def _predict(self, job: tuple[Assembled, str]) -> np.ndarray:
        obs, instruction = job
        return self.policy.predict(model_observation(obs, instruction, self._image_size))

    def _publish_chunk(self, job: tuple[Assembled, str], chunk: np.ndarray, latency: float) -> None:
        obs, _ = job
        msg = chunk_to_msg(chunk, obs.stamp_ns, self.config.joint_names, 1.0 / self.config.rate_hz)
        self._pub.publish(msg)
        self._error = ""
        self._latencies.append(latency)
        self._chunks.append(time.monotonic())

    def _on_inference_error(self, error: Exception) -> None:
        self._error = f"inference failed: {error}"
        self.get_logger().error(self._error)

    def _warm_up(self) -> None:
        from audio_vla_core.model.observation import Observation

        m = self.policy.config
        t0 = time.perf_counter()
        self.policy.predict(
            Observation(
                {c: np.zeros((480, 640, 3), np.uint8) for c in m.vision.cameras},
                np.zeros((m.audio.channels, m.audio.samples), np.float32),
                np.zeros(m.proprio_dim, np.float32),
                self.instruction or "warm up",
            )
        )
        self.get_logger().info(f"warm-up forward {1e3 * (time.perf_counter() - t0):.0f} ms")

    def _report(self) -> None:
        now = time.monotonic()
        chunk_rate = sum(1 for t in self._chunks if now - t <= 2.0) / 2.0
        values = {
            "chunk_rate_hz": f"{chunk_rate:.2f}",
            "refusals": str(self._refusals),
            "waiting_ticks": str(self._waiting),
            "replaced_observations": str(self._worker.replaced),
        }
        if self._latencies:
            lat = np.array(self._latencies) * 1e3
            values.update(
                latency_p50_ms=f"{np.percentile(lat, 50):.1f}",
                latency_p99_ms=f"{np.percentile(lat, 99):.1f}",
            )
        if self._ages:
            values["observation_age_max_ms"] = f"{1e3 * max(self._ages):.1f}"
        if not self.running:
            level, message = diagnostics.OK, "stopped"
        elif self._error:
            level, message = diagnostics.ERROR, self._error
        elif self._last_reasons:
            waiting = "no chunk: " if self._acted else "waiting for inputs: "
            level, message = diagnostics.WARN, waiting + "; ".join(self._last_reasons)
        else:
            level, message = diagnostics.OK, "running"
        status = diagnostics.status(level, f"{self.get_name()}: policy", message, values)
        self._diag.publish(diagnostics.array(self, status))

    def destroy_node(self) -> None:
        self._worker.close()
        super().destroy_node()


# rclpy's default executor is Python that holds the GIL for most of each message it takes;
# beside 60 camera frames and 200 joint states a second the inference thread waited for it.
# The events executor takes messages in C++: median inference 36 ms instead of 53-71 ms
# for a 27 ms forward, on 2 cores.
main = node_main(PolicyNode, executor_factory=EventsExecutor)
