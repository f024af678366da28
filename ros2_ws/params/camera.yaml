# camera_node: publishes image_raw (rgb8) and image_raw/compressed (JPEG) in its namespace.
camera:
  ros__parameters:
    source: "0"               # device index or /dev/videoN, a video file, or an image folder
    fps: 30.0                 # device: requested rate; file/folder: publishing pace (0 = file's own)
    width: 640
    height: 480
    loop: false               # file/folder: start over at the end
    frame_id: camera
    fourcc: MJPG              # device pixel format
    publish_compressed: true
    jpeg_quality: 90
    read_timeout: 1.0         # s without a frame counted as a read timeout (device reopened)
    diagnostics_period: 1.0
