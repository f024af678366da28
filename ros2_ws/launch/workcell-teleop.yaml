description: >-
  Demonstration recording in the MuJoCo workcell: sim_node (physics, both cameras, contact
  audio, the scale) with its scripted expert as the teleop leader arm on an SLCAN pty, the
  driver as teleop observer (the expert's control frames become the action labels), and the
  recorder. `audio-vla record --profile workcell-teleop` drives it; choose the task with
  `--set workcell.task=S5GO` (default EAWM).
requires: []
environment:
  ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
  MUJOCO_GL: osmesa               # CPU rendering (Debian libosmesa6); egl on a GPU machine
nodes:
  - name: workcell
    package: audio_vla_sim
    executable: sim_node
    stop_last: true             # the arm's device: it outlives the driver
    params: workcell.yaml
    parameters:
      slcan: "{run_dir}/piper"
      leader: expert
  - name: piper_driver
    package: piper_driver
    executable: piper_driver_node
    params: piper_driver.yaml
    parameters:
      interface: slcan
      channel: "{run_dir}/piper"
      mode: observer
      realtime_priority: 0
  - name: recorder
    package: audio_vla_core
    executable: recorder_node
    params: recorder.yaml
    parameters:
      topics:
        - /cameras/third_person/image_raw
        - /cameras/wrist/image_raw
        - /contact_mic/audio
        - /piper/joint_states
        - /teleop/leader_joint_states
        - /scale/reading
        - /tcr/score
