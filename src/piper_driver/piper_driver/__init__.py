"""piper_driver."""
