"""Node configs refuse non-finite, out-of-range and empty values with one error naming the key."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from rclpy.exceptions import InvalidTopicNameException
from rclpy.expand_topic_name import expand_topic_name
from rclpy.validate_full_topic_name import validate_full_topic_name
from rclpy.validate_topic_name import validate_topic_name

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.nodes.recorder import RecorderConfig
from audio_vla_core.nodes.run_summary import RunSummaryConfig
from audio_vla_core.nodes.signal_generator import SignalGeneratorConfig
from audio_vla_core.nodes.tcr import TcrConfig
from audio_vla_core.nodes.topic_monitor import TopicMonitorConfig
from audio_vla_core.policy.config import PolicyConfig
from audio_vla_core.tcr.scale import ScaleConfig
from audio_vla_core.validation import MAX_TOPIC_LENGTH, check_range, check_topic
from audio_vla_sim.config import SimNodeConfig
from contact_mic.config import ContactMicConfig
from piper_driver.config import DriverConfig

NAN, INF = math.nan, math.inf

# What a config needs besides its defaults.
REQUIRED: dict[type, dict] = {
    PolicyConfig: {"checkpoint": "checkpoints/tiny"},
    ScaleConfig: {"port": "/dev/ttyUSB0"},
    TopicMonitorConfig: {"topics": ("/a",)},
    SimNodeConfig: {"slcan": "/tmp/piper"},
}

# (config, field, bad value, how the message shows it: None = repr of the value)
BAD = [
    (CameraConfig, "fps", INF, None),
    (CameraConfig, "fps", NAN, None),
    (CameraConfig, "fps", -1.0, None),
    (CameraConfig, "fps", 0.001, None),
    (CameraConfig, "fps", 1e4, None),
    (CameraConfig, "width", 0, None),
    (CameraConfig, "width", 8193, None),
    (CameraConfig, "height", -1, None),
    (CameraConfig, "frame_id", "", None),
    (CameraConfig, "frame_id", "  ", None),
    (CameraConfig, "fourcc", "MJP", None),
    (CameraConfig, "fourcc", "MJP\u00e9", None),
    (CameraConfig, "read_timeout", 0.0, None),
    (CameraConfig, "read_timeout", INF, None),
    (CameraConfig, "read_timeout", NAN, None),
    (CameraConfig, "diagnostics_period", 0.0, None),
    (CameraConfig, "diagnostics_period", NAN, None),
    (CameraConfig, "diagnostics_period", 1e9, None),
    (ContactMicConfig, "sample_rate", 0, None),
    (ContactMicConfig, "sample_rate", 10**7, None),
    (ContactMicConfig, "channels", 0, None),
    (ContactMicConfig, "channels", 65, None),
    (ContactMicConfig, "step_hz", INF, None),
    (ContactMicConfig, "step_hz", NAN, None),
    (ContactMicConfig, "step_hz", -25.0, None),
    (ContactMicConfig, "stall_timeout", NAN, None),
    (ContactMicConfig, "stall_timeout", INF, None),
    (ContactMicConfig, "stall_timeout", 0.02, None),
    (ContactMicConfig, "reopen_backoff_max", 0.0, None),
    (ContactMicConfig, "reopen_backoff_max", INF, None),
    (ContactMicConfig, "diagnostics_period", NAN, None),
    (ContactMicConfig, "topic", "", None),
    (ContactMicConfig, "topic", "contact mic", None),
    (ContactMicConfig, "topic", "/a//b", None),
    (ContactMicConfig, "topic", "/1a", None),
    (ContactMicConfig, "topic", "/a/", None),
    (ContactMicConfig, "topic", "/" + "a" * MAX_TOPIC_LENGTH, "'/aaaa"),
    (ContactMicConfig, "frame_id", "", None),
    (DriverConfig, "bitrate", 0, None),
    (DriverConfig, "bitrate", 2_000_000, None),
    (DriverConfig, "control_rate_hz", INF, None),
    (DriverConfig, "control_rate_hz", NAN, None),
    (DriverConfig, "stale_feedback_s", NAN, None),
    (DriverConfig, "stale_feedback_s", INF, None),
    (DriverConfig, "teleop_timeout_s", 0.0, None),
    (DriverConfig, "reconnect_min_s", NAN, None),
    (DriverConfig, "reconnect_max_s", INF, None),
    (DriverConfig, "slcan_open_delay_s", -0.1, None),
    (DriverConfig, "slcan_open_delay_s", INF, None),
    (DriverConfig, "diagnostics_period_s", NAN, None),
    (DriverConfig, "diagnostics_period_s", INF, None),
    (DriverConfig, "gripper_effort_nm", NAN, "nan"),
    (RecorderConfig, "topics", ("/a", "bad topic"), "'bad topic'"),
    (RecorderConfig, "topics", ("/a", "/a"), "'/a'"),
    (RecorderConfig, "output_dir", "", None),
    (RecorderConfig, "chunk_size", 0, None),
    (RecorderConfig, "chunk_size", 2**31, None),
    (RecorderConfig, "flush_period", NAN, None),
    (RecorderConfig, "flush_period", INF, None),
    (RecorderConfig, "split_duration", -1.0, None),
    (RecorderConfig, "split_duration", NAN, None),
    (RecorderConfig, "min_free_gb", -1.0, None),
    (RecorderConfig, "min_free_gb", NAN, None),
    (RecorderConfig, "queue_limit_mb", -1, None),
    (RecorderConfig, "queue_limit_mb", 2**21, None),
    (RecorderConfig, "diagnostics_period", NAN, None),
    (RecorderConfig, "tcr_node", "/tcr/", None),
    (RecorderConfig, "tcr_timeout", 0.0, None),
    (RecorderConfig, "tcr_timeout", INF, None),
    (PolicyConfig, "device", "gpu", None),
    (PolicyConfig, "device", "cuda:x", None),
    (PolicyConfig, "cpu_threads", 0, None),
    (PolicyConfig, "cpu_threads", 5000, None),
    (PolicyConfig, "rate_hz", INF, None),
    (PolicyConfig, "rate_hz", NAN, None),
    (PolicyConfig, "rate_hz", 0.0, None),
    (PolicyConfig, "replan_every", 0, None),
    (PolicyConfig, "image_max_age", NAN, None),
    (PolicyConfig, "audio_max_age", INF, None),
    (PolicyConfig, "joints_max_age", -1.0, None),
    (PolicyConfig, "camera_topics", ("/a", ""), "''"),
    (PolicyConfig, "joint_topic", "joint states", None),
    (PolicyConfig, "chunk_topic", "/policy//chunk", None),
    (PolicyConfig, "joint_names", ("joint1", "joint1"), "'joint1'"),
    (PolicyConfig, "joint_names", ("joint1", ""), "''"),
    (TcrConfig, "image_topic", "", None),
    (TcrConfig, "scale_topic", "/scale/", None),
    (TcrConfig, "max_image_rate", 0.0, None),
    (TcrConfig, "max_image_rate", NAN, None),
    (TcrConfig, "max_image_rate", INF, None),
    (TcrConfig, "live_period", NAN, None),
    (TcrConfig, "diagnostics_period", INF, None),
    (RunSummaryConfig, "chunk_topic", "", None),
    (RunSummaryConfig, "tcr_topic", "/tcr/", None),
    (RunSummaryConfig, "tcr_topic", "tcr score", None),
    (SignalGeneratorConfig, "image_topic", "", None),
    (SignalGeneratorConfig, "audio_topic", "a b", None),
    (SignalGeneratorConfig, "fps", INF, None),
    (SignalGeneratorConfig, "fps", 0.0, None),
    (SignalGeneratorConfig, "step_hz", NAN, None),
    (SignalGeneratorConfig, "width", 9000, None),
    (SignalGeneratorConfig, "channels", 0, None),
    (SignalGeneratorConfig, "sample_rate", 10**7, None),
    (SignalGeneratorConfig, "frame_id", "", None),
    (SignalGeneratorConfig, "tone_hz", NAN, None),
    (SignalGeneratorConfig, "tone_hz", -1.0, None),
    (SignalGeneratorConfig, "tone_hz", 12000.0, None),  # x 2 channels: above 22.05 kHz
    (TopicMonitorConfig, "topics", ("bad topic",), "'bad topic'"),
    (TopicMonitorConfig, "topics", ("/a", "/a"), "'/a'"),
    (TopicMonitorConfig, "expected_rates", (NAN,), "nan"),
    (TopicMonitorConfig, "expected_rates", (-1.0,), "-1.0"),
    (TopicMonitorConfig, "rate_tolerance", 0.0, None),
    (TopicMonitorConfig, "rate_tolerance", NAN, None),
    (TopicMonitorConfig, "rate_tolerance", 1.5, None),
    (TopicMonitorConfig, "report_period", INF, None),
    (ScaleConfig, "baud", 10**7, None),
    (ScaleConfig, "stable_window", NAN, None),
    (ScaleConfig, "stable_window", INF, None),
    (ScaleConfig, "stable_tolerance_grams", NAN, None),
    (ScaleConfig, "stable_tolerance_grams", -1.0, None),
    (ScaleConfig, "stall_timeout", 0.05, None),
    (ScaleConfig, "stall_timeout", NAN, None),
    (ScaleConfig, "reopen_backoff_max", 0.0, None),
    (ScaleConfig, "frame_id", "", None),
    (ScaleConfig, "diagnostics_period", NAN, None),
    (SimNodeConfig, "feedback_hz", 0.0, None),
    (SimNodeConfig, "feedback_hz", INF, None),
    (SimNodeConfig, "camera_fps", NAN, None),
    (SimNodeConfig, "camera_fps", -1.0, None),
    (SimNodeConfig, "scale_rate_hz", INF, None),
    (SimNodeConfig, "expert_speed", NAN, None),
    (SimNodeConfig, "leader_period_s", INF, None),
    (SimNodeConfig, "diagnostics_period", 0.0, None),
    (SimNodeConfig, "erase_min_force_n", NAN, None),
    (SimNodeConfig, "mark_seed", -1, None),
    (SimNodeConfig, "realtime_priority", 100, None),
    (SimNodeConfig, "wrist_namespace", "/cameras/wrist/", None),
]

# Values at the edges of the ranges, and the documented special values.
GOOD = [
    (CameraConfig, {"fps": 0.0}),  # the file's own rate
    (CameraConfig, {"fps": 1000.0, "width": 8192, "height": 1, "read_timeout": 86400.0}),
    (ContactMicConfig, {"sample_rate": 48000, "step_hz": 1000.0, "topic": "~/audio"}),
    (DriverConfig, {"slcan_open_delay_s": 0.0, "control_rate_hz": 0.01}),
    (RecorderConfig, {"split_duration": 0.0, "min_free_gb": 0.0, "queue_limit_mb": 0,
                      "tcr_node": ""}),
    (PolicyConfig, {"device": "cuda:1", "camera_topics": ("cam_0/image_raw",)}),
    (SignalGeneratorConfig, {"audio_topic": "", "tone_hz": 11025.0}),
    (TopicMonitorConfig, {"expected_rates": (0.0,), "rate_tolerance": 1.0}),
    (ScaleConfig, {"stable_tolerance_grams": 0.0}),
    (SimNodeConfig, {"camera_fps": 0.0, "scale_rate_hz": 0.0, "sim_joint_states_hz": 0.0}),
]


def build(config: type, **fields):
    return config(**{**REQUIRED.get(config, {}), **fields})


@pytest.mark.parametrize("config", sorted({case[0] for case in BAD}, key=lambda c: c.__name__))
def test_defaults_are_valid(config) -> None:
    build(config)


@pytest.mark.parametrize(("config", "fields"), GOOD, ids=lambda x: getattr(x, "__name__", ""))
def test_edge_values_are_accepted(config, fields) -> None:
    made = build(config, **fields)
    assert all(getattr(made, k) == v for k, v in fields.items())


@pytest.mark.parametrize(("config", "field", "value", "shown"), BAD,
                         ids=[f"{c.__name__}-{f}-{v!r:.20}" for c, f, v, _ in BAD])
def test_bad_value_is_one_error_naming_the_parameter_and_value(config, field, value,
                                                               shown) -> None:
    with pytest.raises(ValueError) as caught:
        build(config, **{field: value})
    message = str(caught.value)
    assert caught.type is ValueError
    assert message.startswith((f"{field} ", f"{field}[")), message
    assert (shown or repr(value)) in message, message


def test_range_message_shows_both_bounds_and_the_value() -> None:
    with pytest.raises(ValueError, match=r"^fps must be >= 0\.01 and <= 1000, got inf$"):
        CameraConfig(fps=INF)
    with pytest.raises(ValueError, match=r"^read_timeout must be > 0 and <= 86400, got nan$"):
        CameraConfig(read_timeout=NAN)
    with pytest.raises(ValueError, match=r"^x must be >= 0\.5 and <= 2\.33333, got 3$"):
        check_range("x", 3, 0.5, 7 / 3)


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_a_number_passes_a_range_check_only_inside_the_range(value) -> None:
    try:
        check_range("x", value, -1.0, 1.0, low_open=True)
    except ValueError:
        assert not -1.0 < value <= 1.0
    else:
        assert -1.0 < value <= 1.0 and math.isfinite(value)


def _rclpy_accepts(name: str) -> bool:
    try:
        validate_topic_name(name)
        validate_full_topic_name(expand_topic_name(name, "node", "/ns"))
    except InvalidTopicNameException:
        return False
    return True


def _accepted(name: str) -> bool:
    try:
        check_topic("topic", name)
    except ValueError:
        return False
    return True


TOPICS = st.one_of(
    st.from_regex(r"(~/|/)?[A-Za-z_][A-Za-z0-9_]{0,6}(/[A-Za-z_][A-Za-z0-9_]{0,6}){0,3}",
                  fullmatch=True),
    st.text(alphabet="ab_19/ ~{}.-", max_size=10),
    st.text(max_size=6),
)


@given(TOPICS)
def test_topic_check_accepts_only_names_rclpy_accepts(name) -> None:
    if _accepted(name):
        assert _rclpy_accepts(name), name


@given(TOPICS.filter(lambda n: "~" not in n and "{" not in n and "}" not in n))
def test_topic_check_accepts_every_plain_name_rclpy_accepts(name) -> None:
    """Stricter only on substitutions ({node}) and '~' (rclpy takes '~a' as '/nodea')."""
    assert _accepted(name) == _rclpy_accepts(name), name


def test_node_with_an_infinite_rate_exits_2_with_one_line(ros_env) -> None:
    camera_node = Path(sys.executable).parent / "camera_node"
    result = subprocess.run([str(camera_node), "--ros-args", "-p", "fps:=.inf"], env=ros_env,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr == "error: node 'camera': fps must be >= 0.01 and <= 1000, got inf\n"
    assert "Traceback" not in result.stdout
