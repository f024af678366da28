"""Training the policy from recorded episodes: config, schedule, loop, checkpoints, DDP.

``audio-vla train`` is the entry point (``cli/train.py``); :func:`loop.train` the Python one.
"""
