"""Executables of audio_vla_core: one node per module."""
