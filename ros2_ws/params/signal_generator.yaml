# signal_generator_node: synthetic test-pattern camera and contact-audio streams.
signal_generator:
  ros__parameters:
    image_topic: image_raw        # relative: placed by the node's namespace
    audio_topic: audio            # "" = images only
    fps: 30.0
    width: 640
    height: 480
    sample_rate: 44100
    channels: 2
    step_hz: 25.0                 # one AudioChunk per control step (1764 frames at 44.1 kHz)
    tone_hz: 440.0                # channel c plays tone_hz * (c + 1)
    frame_id: test_pattern
