# policy_node: cameras + contact audio + joint states -> Audio-VLA -> /policy/action_chunk.
policy:
  ros__parameters:
    checkpoint: ""              # checkpoint directory (safetensors + JSON); required
    instruction: ""             # the task in words; also settable at run time (~/instruction topic)
    device: cpu                 # cpu | cuda | cuda:N (bf16 autocast where the GPU supports it)
    cpu_threads: 1              # torch threads on the CPU; the rest of the cores stay with the sensors
    rate_hz: 25.0               # control rate: one observation per tick
    replan_every: 5             # ticks between inferences (5 = a new 1 s chunk 5 times a second)
    image_max_age: 0.1          # s; older inputs mean no chunk, with the reason on /diagnostics
    audio_max_age: 0.1
    joints_max_age: 0.05
    camera_topics: [/cameras/third_person/image_raw, /cameras/wrist/image_raw]
    audio_topic: /contact_mic/audio
    joint_topic: /piper/joint_states
    joint_names: [joint1, joint2, joint3, joint4, joint5, joint6, gripper]
    chunk_topic: /policy/action_chunk
    autostart: true             # act as soon as an instruction is set (else wait for ~/start)
    warmup: true                # one forward at start-up so the first tick is not the slowest
