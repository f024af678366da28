"""piper_driver: AgileX Piper CAN protocol, arm driver, chunk executor, teleop observer, simulator.

Everything outside ``nodes/`` is plain Python (no rclpy), so it runs and is tested without ROS.
"""
