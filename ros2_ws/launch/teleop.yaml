description: >-
  Demonstration recording on the real robot: the Piper pair in master-slave teleop on can0
  (the driver only observes: the leader's control frames become the action labels), both
  cameras, the contact microphones and the recorder. Bring can0 up first:
  `ip link set can0 up type can bitrate 1000000`.
requires: [can, audio, camera]
environment:
  ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
nodes:
  - name: piper_driver
    package: piper_driver
    executable: piper_driver_node
    params: piper_driver.yaml
    parameters: {mode: observer}
    respawn: true
    respawn_delay: 2.0
  - name: third_person_camera
    package: audio_vla_core
    executable: camera_node
    namespace: /cameras/third_person
    params: camera.yaml
    parameters: {source: /dev/video0, frame_id: third_person_camera}
    respawn: true
  - name: wrist_camera
    package: audio_vla_core
    executable: camera_node
    namespace: /cameras/wrist
    params: camera.yaml
    parameters: {source: /dev/video2, frame_id: wrist_camera}
    respawn: true
  - name: contact_mic
    package: contact_mic
    executable: contact_mic_node
    params: contact_mic.yaml
    respawn: true
  - name: recorder
    package: audio_vla_core
    executable: recorder_node
    params: recorder.yaml
    parameters:
      # Real camera frames hardly compress (1.0-1.2x): zstd would spend 16-22 % of a core on
      # them at 56 MB/s, lz4 2-3 % (bench/recording numbers in docs/ARCHITECTURE.md).
      compression: lz4
