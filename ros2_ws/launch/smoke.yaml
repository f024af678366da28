description: >-
  Graph smoke test with no hardware: a synthetic 640x480 camera stream and 2-channel contact
  audio cross process boundaries and a topic monitor reports their rates. Checks ROS, DDS and
  the launcher; it does not run the robot or the policy.
requires: []
environment:
  ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
nodes:
  - name: third_person_camera
    package: audio_vla_core
    executable: signal_generator_node
    namespace: /cameras/third_person
    params: signal_generator.yaml
    remappings:
      audio: /contact_mic/audio
  - name: topic_monitor
    package: audio_vla_core
    executable: topic_monitor_node
    params: topic_monitor.yaml
    parameters:
      topics: [/cameras/third_person/image_raw, /contact_mic/audio]
      expected_rates: [30.0, 25.0]
