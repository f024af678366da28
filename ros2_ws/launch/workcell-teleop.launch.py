"""`ros2 launch` entry for the workcell-teleop profile (full ROS 2 installs only; reads workcell-teleop.yaml)."""
from audio_vla_core.launch.ros_launch import generate_profile_launch


def generate_launch_description():
    return generate_profile_launch(__file__)
