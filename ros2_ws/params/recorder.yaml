# recorder_node: serialized subscriptions -> one rosbag2 MCAP bag per episode.
recorder:
  ros__parameters:
    topics:
      - /cameras/third_person/image_raw
      - /cameras/wrist/image_raw
      - /contact_mic/audio
      - /piper/joint_states
      - /teleop/leader_joint_states
      - /tcr/score
    output_dir: bags            # episodes go to <output_dir>/<task>/<YYYY-MM-DD>/<episode_id>/
    compression: zstd           # zstd | lz4 | none (per MCAP chunk)
    chunk_size: 4194304         # bytes per MCAP chunk before it is compressed and written
    flush_period: 1.0           # s; at most this much is lost if the recorder is killed
    split_duration: 300.0       # s; a new .mcap file after this long (0: one file), so memory stays flat
    chunk_crc: true             # CRC32 per chunk, by which bag check/recover and the dataset find damage
    min_free_gb: 1.0            # refuse to start below this; stop the episode if it gets there
    queue_limit_mb: 320         # messages waiting for the disk beyond this are dropped (counted)
    diagnostics_period: 1.0
    method: teleop              # stored per episode for `audio-vla report` (teleop, audio-vla, ...)
    condition: ""               # seen | unseen | "" (stored per episode)
    receive_thread: true        # batches taken on a thread of its own (false: one executor callback each)
    tcr_node: /tcr              # TCR node whose episodes follow the recorder's ("" = none); absent: unscored
    tcr_timeout: 2.0            # s to wait for each TCR service answer and for the final score
