description: >-
  The closed loop with no hardware: piper-sim on an SLCAN pty as the arm, the real driver
  executing action chunks, synthetic cameras and contact audio, and the policy on the small
  checkpoint shipped in checkpoints/sim-tiny (trained with `audio-vla train` on sim-teleop
  recordings; see docs/policy.md). run_summary reports the run when it ends. `make demo` runs it.
requires: []
environment:
  ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
nodes:
  - name: piper_sim
    package: piper_driver
    executable: piper-sim
    args: [--slcan, "{run_dir}/piper", --enabled]
    ros: false                  # a CAN device emulator, not a ROS node
  - name: piper_driver
    package: piper_driver
    executable: piper_driver_node
    params: piper_driver.yaml
    parameters:
      interface: slcan
      channel: "{run_dir}/piper"
      mode: control
      enable_on_start: true     # the simulator needs no operator to enable it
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
  - name: policy
    package: audio_vla_core
    executable: policy_node
    params: policy.yaml
    parameters:
      checkpoint: "{project}/checkpoints/sim-tiny"
      instruction: follow the demonstration trajectory
  - name: run_summary
    package: audio_vla_core
    executable: run_summary_node
    stop_last: true             # stops after the nodes it reports on: hears their last messages
    params: run_summary.yaml
