# contact_mic_node: two piezo contact microphones on the gripper fingers.
contact_mic:
  ros__parameters:
    device: ""                # input device index or name substring ("" = default input)
    sample_rate: 44100
    channels: 2               # one per gripper finger
    step_hz: 25.0             # one AudioChunk per control step: 1764 frames
    file: ""                  # WAV/FLAC to publish instead of a device ("" = device)
    realtime: true            # file: pace in real time (false = as fast as possible)
    loop: false               # file: start over at the end
    topic: /contact_mic/audio
    frame_id: contact_mic
    stall_timeout: 0.5        # s without a chunk before the device is reopened
    reopen_backoff_max: 5.0   # s, longest wait between reopen attempts
    diagnostics_period: 1.0   # s
    realtime_priority: 60     # SCHED_FIFO of the capture thread, above the piper driver's 50; 0 = off
