"""Episode recording to rosbag2-compatible MCAP, crash recovery and bag inspection."""
