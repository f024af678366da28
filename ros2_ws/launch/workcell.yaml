description: >-
  The MuJoCo workcell on its own: sim_node (physics, both cameras, contact audio, the scale)
  with the arm on an SLCAN pty and the driver in control mode, so /piper/joint_command and
  /policy/action_chunk move the simulated arm. Add a policy or a tcr node beside it; for
  EAWM at 320x240 the board's corners are in docs/sim.md.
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
  - name: piper_driver
    package: piper_driver
    executable: piper_driver_node
    params: piper_driver.yaml
    parameters:
      interface: slcan
      channel: "{run_dir}/piper"
      realtime_priority: 0
      stale_feedback_s: 0.1
