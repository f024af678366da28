"""ROS 2 adapters: the only modules of piper_driver that import rclpy."""
