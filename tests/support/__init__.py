"""Test harness: real node processes on an isolated ROS graph, always torn down."""
