description: >-
  The policy closed loop in the MuJoCo workcell (EAWM): sim_node (physics, both cameras,
  contact audio) with the arm on an SLCAN pty, the driver executing action chunks, the policy
  on checkpoints/workcell-eawm-tiny (trained with `audio-vla train` on workcell-teleop
  recordings of the scripted expert; docs/policy.md), tcr_node scoring the whiteboard from the
  third-person camera, and run_summary reporting the run when it ends.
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
      task: EAWM
  - name: piper_driver
    package: piper_driver
    executable: piper_driver_node
    params: piper_driver.yaml
    parameters:
      interface: slcan
      channel: "{run_dir}/piper"
      mode: control
      enable_on_start: true     # the simulator needs no operator to enable it
      stale_feedback_s: 0.1
  - name: policy
    package: audio_vla_core
    executable: policy_node
    params: policy.yaml
    parameters:
      checkpoint: "{project}/checkpoints/workcell-eawm-tiny"
      instruction: erase the whiteboard
  - name: tcr
    package: audio_vla_core
    executable: tcr_node
    params: tcr.yaml
    parameters:
      autostart_task: EAWM
      # the workcell's board in its 320x240 third-person image (docs/sim.md)
      board_corners: [143.6, 97.4, 225.8, 97.4, 240.5, 151.8, 139.9, 151.8]
      board_width_mm: 400.0
      board_height_mm: 300.0
  - name: run_summary
    package: audio_vla_core
    executable: run_summary_node
    stop_last: true             # hears tcr_node's final score, sent as tcr_node stops
    params: run_summary.yaml
