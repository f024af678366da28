rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths:
  - sim_follow_20261214-003410_0.mcap
  duration:
    nanoseconds: 8070312914
  starting_time:
    nanoseconds_since_epoch: 1797208450287977544
  message_count: 3430
  topics_with_message_count:
  - topic_metadata:
      name: /cameras/third_person/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: best_effort
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
    message_count: 239
  - topic_metadata:
      name: /contact_mic/audio
      type: audio_vla_msgs/msg/AudioChunk
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_28038d2501bcf81f4223021f9caa134d58913f0db782303609e72fbbf41651fe
    message_count: 202
  - topic_metadata:
      name: /cameras/wrist/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: best_effort
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
    message_count: 241
  - topic_metadata:
      name: /piper/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 1374
  - topic_metadata:
      name: /teleop/leader_joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 1374
  compression_format: ''
  compression_mode: ''
  files:
  - path: sim_follow_20261214-003410_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797208450287977544
    duration:
      nanoseconds: 8070312914
    message_count: 3430
  custom_data:
    audio_vla.task: sim_follow
    audio_vla.instruction: follow the demonstration trajectory
    audio_vla.operator: ''
    audio_vla.episode_id: sim_follow_20261214-003410
    audio_vla.method: teleop
    audio_vla.condition: ''
    audio_vla.started: '2026-12-14T00:34:10.190'
    audio_vla.success: 'true'
    audio_vla.notes: unattended, 8 s
    audio_vla.tcr_note: no TCR node (/tcr/start_episode is not offered)
    audio_vla.stopped: '2026-12-14T00:34:18.359'
  ros_distro: jazzy
