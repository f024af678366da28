"""Launch profiles (YAML in ros2_ws/launch/) and the process supervisor behind `audio-vla up`."""
