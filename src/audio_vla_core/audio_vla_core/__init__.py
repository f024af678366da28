"""audio_vla_core."""
