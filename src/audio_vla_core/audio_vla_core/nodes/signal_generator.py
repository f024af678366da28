"""signal_generator_node: synthetic camera and contact-audio streams for checking a graph.

Publishes a 640x480 rgb8 test pattern (with a burned-in frame counter) and 2-channel AudioChunks
of one control step each, in the same formats and QoS as the real sensor nodes, so transport,
DDS settings and bandwidth can be checked with no hardware (the `smoke` profile).
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.node import Node
from rclpy.time import Duration
from sensor_msgs.msg import Image

from audio_vla_core import validation
from audio_vla_core.ros import qos
from audio_vla_core.ros.conversions import audio_to_msg, image_to_msg
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_core.signals import pattern_image, tone
from audio_vla_msgs.msg import AudioChunk


@dataclass(frozen=True)
class SignalGeneratorConfig:
    image_topic: str = "image_raw"
    audio_topic: str = "audio"  # "" = no audio
    fps: float = 30.0
    width: int = 640
    height: int = 480
    sample_rate: int = 44100
    channels: int = 2
    step_hz: float = 25.0
    tone_hz: float = 440.0
    frame_id: str = "test_pattern"

    def __post_init__(self) -> None:
        validation.check_topic("image_topic", self.image_topic)
        if self.audio_topic:
            validation.check_topic("audio_topic", self.audio_topic)
        validation.check_rate("fps", self.fps)
        validation.check_rate("step_hz", self.step_hz)
        validation.check_range("width", self.width, 1, validation.MAX_IMAGE_SIDE)
        validation.check_range("height", self.height, 1, validation.MAX_IMAGE_SIDE)
        validation.check_range("channels", self.channels, 1, validation.MAX_AUDIO_CHANNELS)
        validation.check_positive("sample_rate", self.sample_rate, validation.MAX_SAMPLE_RATE)
        validation.check_name("frame_id", self.frame_id)
        if self.sample_rate % self.step_hz:
            raise ValueError(
                f"sample_rate {self.sample_rate} is not a whole number of frames per "
                f"{self.step_hz} Hz step"
            )
        # Channel c plays tone_hz * (c + 1): the top one must stay below the Nyquist frequency.
        validation.check_range("tone_hz", self.tone_hz, 0,
                               self.sample_rate / (2 * self.channels))

    @property
    def block_frames(self) -> int:
        return int(self.sample_rate / self.step_hz)


class SignalGeneratorNode(Node):
    def __init__(self) -> None:
        super().__init__("signal_generator")
        self.config = declare_config(self, SignalGeneratorConfig)
        c = self.config
        self._image_pub = self.create_publisher(Image, c.image_topic, qos.IMAGE)
        self._audio_pub = (
            self.create_publisher(AudioChunk, c.audio_topic, qos.AUDIO) if c.audio_topic else None
        )
        self._frame = 0
        self._first_frame = 0
        self._audio_start = self.get_clock().now()
        self.create_timer(1.0 / c.fps, self._publish_image)
        if self._audio_pub is not None:
            self.create_timer(1.0 / c.step_hz, self._publish_audio)
        audio = (
            f"{c.channels} ch audio at {c.sample_rate} Hz in {c.block_frames}-frame chunks on "
            f"'{self._audio_pub.topic_name}'"
            if self._audio_pub
            else "no audio"
        )
        self.get_logger().info(
            f"test pattern {c.width}x{c.height} at {c.fps:g} fps on "
            f"'{self._image_pub.topic_name}', {audio}"
        )

    def _publish_image(self) -> None:
        c = self.config
        image = pattern_image(self._frame, c.height, c.width)
        stamp = self.get_clock().now().to_msg()
        self._image_pub.publish(image_to_msg(image, stamp, c.frame_id))
        self._frame += 1

    def _publish_audio(self) -> None:
        # Like a sound card, the sample clock runs on while a tick is late: publish every block
        # that is due, so the stream keeps its rate and stays gap-free under CPU load.
        c = self.config
        elapsed = self.get_clock().now() - self._audio_start
        due = elapsed.nanoseconds * c.sample_rate // 10**9 // c.block_frames + 1
        while self._first_frame // c.block_frames < due:
            self._publish_block()

    def _publish_block(self) -> None:
        c = self.config
        block = tone(
            self._first_frame,
            c.block_frames,
            channels=c.channels,
            sample_rate=c.sample_rate,
            freq_hz=c.tone_hz,
        )
        # Stamps follow the synthetic sample clock, as a real device clock would.
        stamp = self._audio_start + Duration(nanoseconds=self._first_frame * 10**9 // c.sample_rate)
        self._audio_pub.publish(
            audio_to_msg(
                block,
                first_frame=self._first_frame,
                sample_rate=c.sample_rate,
                stamp=stamp.to_msg(),
                frame_id=c.frame_id,
            )
        )
        self._first_frame += c.block_frames


main = node_main(SignalGeneratorNode)
