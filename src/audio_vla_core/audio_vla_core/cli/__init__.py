"""The audio-vla command line."""
