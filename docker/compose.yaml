# Audio-VLA deployment: the robot PC (drivers, sensors) and the GPU inference server, talking
# ROS 2 over the network. docker/README.md is the manual; in short, on each host:
#
#   cp docker/example.env docker/.env        # then set ROS_DOMAIN_ID (one per robot), peers
#   docker compose -f docker/compose.yaml run --rm doctor           # robot PC: CAN, audio, cameras
#   docker compose -f docker/compose.yaml run --rm gpu-doctor       # GPU server: torch and GPU
#   docker compose -f docker/compose.yaml --profile robot up -d     # robot PC: driver and sensors
#
# Compose profiles (`--profile`) pick the services of one host; they are not the launch
# profiles of `audio-vla up` (ros2_ws/launch/*.yaml). Every service runs on the host's network
# (the host's can0 and DDS discovery) and IPC namespace (Fast DDS shared memory between
# containers), with the Fast DDS profile in ros2_ws/dds/ mounted read-only.
name: audio-vla

x-ros-environment: &ros-environment
  ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:?set ROS_DOMAIN_ID in docker/.env, one per robot (0-101)}
  ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
  # The other host's address(es), ';'-separated: unicast discovery for networks that do not
  # carry multicast between the two hosts (other subnet, Wi-Fi, managed switches).
  ROS_STATIC_PEERS: ${ROS_STATIC_PEERS:-}
  FASTRTPS_DEFAULT_PROFILES_FILE: /opt/audio-vla/ros2_ws/dds/fastdds_two_hosts.xml
  PYTHONUNBUFFERED: "1"

x-robot-pc: &robot-pc
  image: ${AUDIO_VLA_ROBOT_IMAGE:-audio-vla/robot:latest}
  build:
    context: ..
    dockerfile: docker/robot.Dockerfile
  platform: linux/amd64
  network_mode: host
  ipc: host
  init: true
  stop_signal: SIGINT
  stop_grace_period: 10s
  environment: *ros-environment
  # The host's /dev, so cameras and sound cards plugged in (or re-enumerated) after the
  # container started are seen; the cgroup rules grant V4L2 (major 81: /dev/video*) and ALSA
  # (major 116: /dev/snd/*) only.
  device_cgroup_rules:
    - "c 81:* rmw"
    - "c 116:* rmw"
  volumes:
    - /dev:/dev
    - ../ros2_ws/dds:/opt/audio-vla/ros2_ws/dds:ro
    - ${BAGS_DIR:-../bags}:/opt/audio-vla/bags
    - ${CHECKPOINTS_DIR:-../checkpoints}:/opt/audio-vla/checkpoints:ro

x-gpu-server: &gpu-server
  image: ${AUDIO_VLA_GPU_IMAGE:-audio-vla/gpu:latest}
  build:
    context: ..
    dockerfile: docker/gpu.Dockerfile
  platform: linux/amd64
  network_mode: host
  ipc: host
  init: true
  stop_signal: SIGINT
  stop_grace_period: 10s
  environment: *ros-environment
  volumes:
    - ../ros2_ws/dds:/opt/audio-vla/ros2_ws/dds:ro
    - ${BAGS_DIR:-../bags}:/opt/audio-vla/bags
    - ${CHECKPOINTS_DIR:-../checkpoints}:/opt/audio-vla/checkpoints:ro

# Every GPU of the host, through the NVIDIA Container Toolkit.
x-all-gpus: &all-gpus
  resources:
    reservations:
      devices:
        - driver: nvidia
          count: all
          capabilities: [gpu]

services:
  # --- robot PC (--profile robot): the arm and the sensors -----------------------------------
  piper-driver:
    <<: *robot-pc
    profiles: [robot]
    # socketcan on can0 (bring it up on the host first), mode "control" (chunk executor on).
    command: [piper_driver_node]
    restart: unless-stopped
    # For the driver's realtime_priority parameter (SCHED_FIFO control loop).
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 99
      memlock: -1

  contact-mic:
    <<: *robot-pc
    profiles: [robot]
    # CONTACT_MIC_DEVICE: an input-device index or a name substring ("" = default input).
    command:
      - contact_mic_node
      - --ros-args
      - --params-file
      - /opt/audio-vla/ros2_ws/params/contact_mic.yaml
      - -p
      - "device:='${CONTACT_MIC_DEVICE:-}'"
    restart: unless-stopped
    # For the node's realtime_priority parameter (SCHED_FIFO capture thread, above the driver).
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 99
      memlock: -1

  # The two cameras, by device path: prefer the stable /dev/v4l/by-id/... names. (A params
  # file keyed by node name would not reach a namespaced node run directly, hence `-p`.)
  camera-third-person:
    <<: *robot-pc
    profiles: [robot]
    command:
      - camera_node
      - --ros-args
      - -r
      - "__ns:=/cameras/third_person"
      - -p
      - "source:='${CAMERA_THIRD_PERSON:-/dev/video0}'"
    restart: unless-stopped

  camera-wrist:
    <<: *robot-pc
    profiles: [robot]
    command:
      - camera_node
      - --ros-args
      - -r
      - "__ns:=/cameras/wrist"
      - -p
      - "source:='${CAMERA_WRIST:-/dev/video2}'"
    restart: unless-stopped

  # --- checks (--profile check): run these first, with `run --rm` ----------------------------
  doctor:
    <<: *robot-pc
    profiles: [check]
    command: [audio-vla, doctor]

  # The launcher's own smoke test, kept on this host (its topics would otherwise reach the
  # other host on the robot's domain).
  smoke:
    <<: *robot-pc
    profiles: [check]
    environment:
      <<: *ros-environment
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
      ROS_STATIC_PEERS: ""  # static peers would be reached even from LOCALHOST
    command: [audio-vla, up, smoke, --duration, "10"]

  gpu-doctor:
    <<: *gpu-server
    profiles: [check, gpu]
    deploy: *all-gpus
    command: [audio-vla, doctor]

  # Two-host link check: a 640x480 30 fps test pattern and 25 Hz audio published on the robot
  # PC, their rate and longest gap measured on the GPU server (Ctrl-C prints the summary).
  link-source:
    <<: *robot-pc
    profiles: [check]
    command: [signal_generator_node, --ros-args, -r, "__ns:=/link_check"]

  link-monitor:
    <<: *gpu-server
    profiles: [check]
    command:
      - topic_monitor_node
      - --ros-args
      - --params-file
      - /opt/audio-vla/ros2_ws/params/topic_monitor.yaml
      - -p
      - "topics:=[/link_check/image_raw, /link_check/audio]"
      - -p
      - "expected_rates:=[30.0, 25.0]"
