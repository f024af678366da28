description: >-
  Demonstration recording with no hardware: piper-sim on an SLCAN pty with its scripted leader
  arm (the master in master-slave teleop), the driver as teleop observer, synthetic cameras
  and contact audio, and the recorder. `audio-vla record --profile sim-teleop` drives it.
requires: []
environment:
  ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
nodes:
  - name: piper_sim
    package: piper_driver
    executable: piper-sim
    args: [--slcan, "{run_dir}/piper", --leader, --enabled]
    ros: false                  # a CAN device emulator, not a ROS node
  - name: piper_driver
    package: piper_driver
    executable: piper_driver_node
    params: piper_driver.yaml
    parameters:
      interface: slcan
      channel: "{run_dir}/piper"
      mode: observer
      realtime_priority: 0
  - name: third_person_camera
    package: audio_vla_core
    executable: signal_generator_node
    namespace: /cameras/third_person
    params: signal_generator.yaml
    remappings: {audio: /contact_mic/audio}
  - name: wrist_camera
    package: audio_vla_core
    executable: signal_generator_node
    namespace: /cameras/wrist
    params: signal_generator.yaml
    parameters: {audio_topic: ""}
  - name: recorder
    package: audio_vla_core
    executable: recorder_node
    params: recorder.yaml
