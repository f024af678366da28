"""Constants shared by the model tests: the tokenizer's words and the Piper's limits."""
from __future__ import annotations

import numpy as np

from audio_vla_core.model.normalization import NormStats

WORDS = ("In : What action should the robot take to ? Out pick up the red blue cup place it on "
         "plate pour water open close gripper wipe table").split()
# The Piper's joint limits (rad) and gripper stroke (m).
LOW = np.array([-2.618, 0.0, -2.967, -1.745, -1.22, -2.094, 0.0], dtype=np.float32)
HIGH = np.array([2.618, 3.14, 0.0, 1.745, 1.22, 2.094, 0.07], dtype=np.float32)
STATS = NormStats(action_min=LOW, action_max=HIGH, proprio_min=LOW, proprio_max=HIGH)
