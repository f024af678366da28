# piper_driver_node: the AgileX Piper on CAN (joint states, diagnostics, chunk executor, teleop).
# Every parameter with its default; units are SI (rad, rad/s; gripper m, m/s).
piper_driver:
  ros__parameters:
    interface: socketcan          # python-can interface: socketcan (robot), slcan, virtual
    channel: can0                 # socketcan: can0; slcan: serial device or piper-sim's symlink
    bitrate: 1000000              # the Piper's CAN runs at 1 Mbit/s (socketcan: set by `ip link`)
    mode: control                 # control: executes chunks/commands; observer: listens only (teleop)
    enable_on_start: false        # enable + arm at first feedback (simulator); robot: /piper/enable
    control_rate_hz: 25.0         # setpoint/hold tick rate; chunk points go out at their own times
    blend_steps: 0                # linear blend from the old chunk into a new one over N ticks
    stale_feedback_s: 0.05        # older joint feedback than this: hold the last measured position
    max_joint_speed: [1.5, 1.5, 1.5, 2.0, 2.0, 2.0, 0.1]       # per joint; gripper last
    joint_lower_limits: [-2.618, 0.0, -2.967, -1.745, -1.22, -2.094, 0.0]  # may only be tighter
    joint_upper_limits: [2.618, 3.14, 0.0, 1.745, 1.22, 2.094, 0.07]      # than the arm's
    speed_percent: 100            # the arm's own speed scaling in MOVE J (0x151), 1..100
    gripper_effort_nm: 1.0        # gripper force limit sent with every target, 0..5 N*m
    teleop_timeout_s: 0.5         # leader frames within this: teleop active, driver never commands
    reconnect_min_s: 0.1          # bus reopen back-off, doubling up to reconnect_max_s
    reconnect_max_s: 2.0
    slcan_open_delay_s: 0.0       # python-can's slcan waits this long after opening the port
    realtime_priority: 50         # SCHED_FIFO priority of the control thread (receive: one lower);
                                  # 0 = normal scheduling; refused without CAP_SYS_NICE / rtprio
    diagnostics_period_s: 1.0
