"""sim_node: the MuJoCo workcell in real time, the arm on an SLCAN link for piper_driver_node.

Physics advances on piper-sim's feedback thread (200 Hz ticks, 2 ms substeps): the emulated arm
takes its control frames from the bus, the MuJoCo servos follow its reference, and its feedback
frames carry MuJoCo's measured joints. After each tick the contact audio's finished 25 Hz chunks
are published (``/contact_mic/audio``, as contact_mic_node does: 1764 frames, ``first_frame``
counting from simulation start, ``header.stamp`` = time of the first frame). A render thread
draws both cameras at ``camera_fps`` into ``<namespace>/image_raw`` (rgb8) and
``image_raw/compressed`` (JPEG), as camera_node does. Timers publish the scale (S5GO, as
scale_node does), MuJoCo's own joint states and ``/diagnostics``. Simulated time t is stamped
as the wall-clock time of simulation start plus t.
"""

from __future__ import annotations

import threading
import time

import cv2
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import CompressedImage, Image, JointState

from audio_vla_core.nodes.scale import READINGS
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.conversions import audio_to_msg, image_to_msg
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_msgs.msg import AudioChunk, ScaleReading
from audio_vla_sim.config import SimNodeConfig
from audio_vla_sim.contact_audio import AudioBlock, AudioConfig
from audio_vla_sim.erasing import EraseConfig
from audio_vla_sim.gl import check_backend
from piper_driver.limits import JOINT_NAMES

CAMERAS = ("third_person", "wrist")


class SimNode(Node):
    def __init__(self) -> None:
        super().__init__("workcell")
        self.config = c = declare_config(self, SimNodeConfig)
        check_backend()  # before the model loads: a missing GL library is one line at start
        from audio_vla_sim.assembly import build_simulation

        self.sim = build_simulation(
            c, erase=EraseConfig(min_force_n=c.erase_min_force_n), audio=AudioConfig(),
            audio_sink=self._publish_audio)
        self._audio_pub = self.create_publisher(AudioChunk, c.audio_topic, qos.AUDIO)
        namespaces = {"third_person": c.third_person_namespace, "wrist": c.wrist_namespace}
        self._image_pubs = {
            cam: (self.create_publisher(Image, f"{ns}/image_raw", qos.IMAGE),
                  self.create_publisher(CompressedImage, f"{ns}/image_raw/compressed", qos.IMAGE)
                  if c.publish_compressed else None)
            for cam, ns in namespaces.items()}
        self._scale_pub = self.create_publisher(ScaleReading, c.scale_topic, READINGS) \
            if self.sim.world.has_scale else None
        self._joints_pub = self.create_publisher(JointState, c.sim_joint_states_topic, 10)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self._stop = threading.Event()
        self._frames = self._chunks = self._late_frames = 0
        self._epoch_ns = time.time_ns()
        self.sim.start()
        self._render_thread = threading.Thread(target=self._render_loop, name="sim-render",
                                               daemon=True)
        if c.camera_fps > 0:
            self._render_thread.start()
        if self._scale_pub is not None and c.scale_rate_hz > 0:
            self.create_timer(1.0 / c.scale_rate_hz, self._publish_scale)
        if c.sim_joint_states_hz > 0:
            self.create_timer(1.0 / c.sim_joint_states_hz, self._publish_joints)
        self.create_timer(c.diagnostics_period, self._report)
        self._last_report = (time.monotonic(), 0.0, 0, 0)
        self.get_logger().info(
            f"workcell {c.task}: arm on SLCAN {c.slcan}, leader {c.leader}, cameras "
            f"{c.camera_width}x{c.camera_height} at {c.camera_fps:g} fps, audio on "
            f"'{self._audio_pub.topic_name}'")

    def _stamp(self, sim_time: float):
        return Time(nanoseconds=self._epoch_ns + round(sim_time * 1e9)).to_msg()

    # --- physics thread --------------------------------------------------------------------------

    def _publish_audio(self, block: AudioBlock) -> None:
        rate = self.sim.outputs.audio.config.sample_rate
        self._audio_pub.publish(audio_to_msg(
            block.data, first_frame=block.first_frame, sample_rate=rate,
            stamp=self._stamp(block.first_frame / rate), frame_id="contact_mic"))
        self._chunks += 1

    # --- render thread ---------------------------------------------------------------------------

    def _render_loop(self) -> None:
        c = self.config
        period = 1.0 / c.camera_fps
        renderer = self.sim.renderer
        due = time.monotonic()
        while not self._stop.is_set():
            sim_time, images = renderer.render()
            stamp = self._stamp(sim_time)
            for cam, rgb in images.items():
                self._publish_image(cam, rgb, stamp)
            self._frames += 1
            due += period
            delay = due - time.monotonic()
            if delay < -period:  # behind by more than a frame: skip, never burst
                self._late_frames += 1
                due = time.monotonic()
            elif delay > 0:
                self._stop.wait(delay)
        renderer.close()

    def _publish_image(self, cam: str, rgb, stamp) -> None:
        raw, jpeg_pub = self._image_pubs[cam]
        frame_id = f"{cam}_camera"
        raw.publish(image_to_msg(rgb, stamp, frame_id))
        if jpeg_pub is not None:
            ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                                    [cv2.IMWRITE_JPEG_QUALITY, self.config.jpeg_quality])
            if ok:
                msg = CompressedImage(format="jpeg", data=jpeg.tobytes())
                msg.header.stamp, msg.header.frame_id = stamp, frame_id
                jpeg_pub.publish(msg)

    # --- executor timers -------------------------------------------------------------------------

    def _publish_scale(self) -> None:
        value = self.sim.outputs.scale_reading()
        if value is None or self._scale_pub is None:
            return
        msg = ScaleReading(grams=float(value.grams), stable=value.stable, raw_unit="g")
        msg.header.stamp, msg.header.frame_id = self._stamp(value.time), "scale"
        self._scale_pub.publish(msg)

    def _publish_joints(self) -> None:
        world = self.sim.world
        with world.lock:
            t = world.time
            q, v = world.measured()
        msg = JointState(name=list(JOINT_NAMES), position=q, velocity=v)
        msg.header.stamp = self._stamp(t)
        self._joints_pub.publish(msg)

    def _report(self) -> None:
        now = time.monotonic()
        t0, sim0, frames0, chunks0 = self._last_report
        sim_time = self.sim.world.time
        wall = max(now - t0, 1e-6)
        self._last_report = (now, sim_time, self._frames, self._chunks)
        rtf = (sim_time - sim0) / wall
        lag = (time.time_ns() - self._epoch_ns) / 1e9 - sim_time
        outputs = self.sim.outputs
        values = {
            "sim_time_s": f"{sim_time:.3f}",
            "real_time_factor": f"{rtf:.3f}",
            "lag_s": f"{lag:.3f}",
            "lost_s": f"{self.sim.device.lost_s:.3f}",  # stalls too long to catch up
            "camera_rate_hz": f"{(self._frames - frames0) / wall:.2f}",
            "late_frames": str(self._late_frames),
            "audio_chunks_per_s": f"{(self._chunks - chunks0) / wall:.2f}",
            "impacts": str(outputs.tracker.impacts),
            "scrape_segments": str(outputs.tracker.scrape_segments),
            "clipped_samples": str(outputs.audio.clipped),
            "late_physics_ticks": str(self.sim.runner.late_ticks),
            "mark_area_cm2": f"{self.sim.world.board.mark_area_m2() * 1e4:.2f}",
        }
        level, message = diagnostics.OK, "running"
        if rtf < 0.9:
            level, message = diagnostics.WARN, f"slower than real time ({rtf:.2f}x)"
        self._diag.publish(diagnostics.array(
            self, diagnostics.status(level, f"{self.get_name()}: workcell", message, values,
                                     self.config.task)))

    def destroy_node(self) -> None:
        self._stop.set()
        if self._render_thread.is_alive():
            self._render_thread.join(timeout=2.0)
        self.sim.close()
        super().destroy_node()


main = node_main(SimNode)
