# sim_node (audio_vla_sim): the MuJoCo workcell in real time. The arm is on an SLCAN pty for
# piper_driver_node; cameras, contact audio and the scale publish like the real sensor nodes.
workcell:
  ros__parameters:
    task: EAWM                  # EAWM (whiteboard, eraser in hand) | S5GO (oats, spoon, scale)
    slcan: ""                   # required: SLCAN symlink path (the driver's channel)
    leader: none                # none | expert (scripted demonstrations, teleop leader) | sine
    leader_period_s: 6.0        # sine leader's loop (s)
    expert_speed: 1.0           # expert speed factor
    enabled: false              # start enabled in CAN control, MOVE J (always with a leader)
    feedback_hz: 200.0          # emulated arm feedback rate = physics tick rate
    realtime_priority: 0        # SCHED_FIFO for the physics/CAN threads (0 = normal)
    camera_width: 320
    camera_height: 240
    camera_fps: 30.0            # both cameras; 0 = no rendering
    third_person_namespace: /cameras/third_person
    wrist_namespace: /cameras/wrist
    publish_compressed: true    # also image_raw/compressed (JPEG)
    jpeg_quality: 90
    audio_topic: /contact_mic/audio
    sound_library: ""           # folder with index.csv + recordings; "" = shipped library
    scale_topic: /scale/reading # S5GO only
    scale_rate_hz: 10.0
    sim_joint_states_topic: /sim/joint_states   # MuJoCo's joints (ground truth)
    sim_joint_states_hz: 50.0
    erase_min_force_n: 1.0      # eraser pad force below this wipes nothing
    mark_seed: 0                # which marks are drawn on the board
    diagnostics_period: 1.0
