"""numpy <-> ROS message conversions shared by the sensor nodes, the policy and the tests."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from sensor_msgs.msg import Image
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from audio_vla_msgs.msg import AudioChunk

_ENCODINGS = {"rgb8": 3, "bgr8": 3, "mono8": 1}


def image_to_msg(image: np.ndarray, stamp: Time, frame_id: str, encoding: str = "rgb8") -> Image:
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(image.shape[0]), int(image.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = msg.width * _ENCODINGS[encoding]
    msg.data = np.ascontiguousarray(image, dtype=np.uint8).tobytes()
    return msg


def msg_to_image(msg: Image) -> np.ndarray:
    """A read-only HxWxC view of the message buffer (no copy)."""
    channels = _ENCODINGS.get(msg.encoding)
    if channels is None:
        raise ValueError(
            f"unsupported image encoding {msg.encoding!r}; expected one of {sorted(_ENCODINGS)}"
        )
    data = np.frombuffer(msg.data, dtype=np.uint8)
    return data.reshape(msg.height, msg.step)[:, : msg.width * channels].reshape(
        msg.height, msg.width, channels
    )


def audio_to_msg(
    block: np.ndarray, *, first_frame: int, sample_rate: int, stamp: Time, frame_id: str = ""
) -> AudioChunk:
    """``block`` is frames x channels float32; the message carries it interleaved."""
    msg = AudioChunk()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.sample_rate = int(sample_rate)
    msg.channels = int(block.shape[1])
    msg.first_frame = int(first_frame)
    msg.frames = int(block.shape[0])
    msg.data = np.ascontiguousarray(block, dtype=np.float32).reshape(-1)
    return msg


def msg_to_audio(msg: AudioChunk) -> np.ndarray:
    """frames x channels float32 view of the message's interleaved samples."""
    data = np.frombuffer(msg.data, dtype=np.float32)
    if data.size != msg.frames * msg.channels:
        raise ValueError(
            f"AudioChunk holds {data.size} samples, "
            f"header says {msg.frames} frames x {msg.channels} channels"
        )
    return data.reshape(msg.frames, msg.channels)


def chunk_to_msg(
    chunk: np.ndarray, stamp_ns: int, joint_names: Sequence[str], period_s: float
) -> JointTrajectory:
    """A ``K x D`` action chunk as a trajectory: point k is due ``k * period_s`` after the
    observation the chunk was predicted from (``header.stamp``)."""
    msg = JointTrajectory()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    msg.joint_names = list(joint_names)
    rows = np.asarray(chunk, dtype=np.float64).tolist()
    for k, positions in enumerate(rows):
        sec, nanosec = divmod(round(k * period_s * 1e9), 1_000_000_000)
        msg.points.append(
            JointTrajectoryPoint(
                positions=positions, time_from_start=Duration(sec=sec, nanosec=nanosec)
            )
        )
    return msg
