"""ROS adapters shared by the nodes of every package: node start-up and parameters."""
