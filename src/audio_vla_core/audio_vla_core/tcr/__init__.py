"""Task Completion Rate (TCR) scoring: food scale, whiteboard, per-episode scores and reports.

Plain Python (numpy, OpenCV, pyserial, rosbags); the ROS nodes in ``audio_vla_core.nodes.scale``
and ``audio_vla_core.nodes.tcr`` are thin adapters around these modules.
"""
