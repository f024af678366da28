# scale_node: a food scale on a serial port -> /scale/reading (audio_vla_msgs/ScaleReading).
scale:
  ros__parameters:
    port: ""                    # required: serial device, e.g. /dev/ttyUSB0 or a udev symlink
    baud: 9600
    bytesize: 8                 # 7 or 8 (A&D scales default to 7E1)
    parity: "N"                 # N, E or O
    stopbits: 1
    format: status              # status ("ST,GS,+  5.00 g"), plain ("+0005.00 g"), sics ("S S 5.00 g")
    stable_window: 0.5          # s; formats without a stable flag: settled when the readings of
    stable_tolerance_grams: 0.05  # the last window all lie within this many grams
    stall_timeout: 2.0          # s without a line before the port is reopened
    reopen_backoff_max: 5.0     # s, longest wait between reopen attempts
    frame_id: scale
    diagnostics_period: 1.0     # s
