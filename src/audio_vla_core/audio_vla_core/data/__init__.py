"""Training data from recorded episode bags: 25 Hz samples read through the MCAP chunk index.

``spec`` says what a sample holds; ``index`` scans a bag once into per-step tables by the
rules in ``alignment`` (``index_cache`` keeps the scans); ``bagfile`` reads single messages
back by chunk, ``reader`` and ``image`` turn them into a step's frames and audio window, and
``dataset`` into samples. ``stats``, ``split``, ``augment`` and ``discovery`` are the pieces
around it. No ROS imports.
"""
