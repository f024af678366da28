# tcr_node: Task Completion Rate per episode; services /tcr/start_episode, /tcr/stop_episode,
# final scores on /tcr/score (reliable, transient local), live scores on /tcr/score/live.
tcr:
  ros__parameters:
    image_topic: /cameras/third_person/image_raw   # whiteboard camera (EAWM)
    scale_topic: /scale/reading                    # food scale (S5GO)
    max_image_rate: 5.0         # whiteboard frames scored per second at most
    live_period: 0.5            # s between live scores
    diagnostics_period: 1.0     # s
    autostart_task: ""          # score this task from start-up to shutdown (unattended runs); "" = services
    # S5GO: settled grams scooped, success within target_grams +- tolerance_grams.
    target_grams: 5.0
    tolerance_grams: 1.0
    scale_mode: removed         # removed: scale under the bowl; added: under the receiving container
    # EAWM: the whiteboard.
    board_corners: []           # x1,y1,...,x4,y4 clockwise from top-left (px); [] = detect
    board_width_mm: 600.0
    board_height_mm: 450.0
    mm_per_px: 1.0              # resolution of the rectified board
    border_mm: 10.0             # band along the board edge that is not scored
    markers: [red, black]       # names (red, black, blue, green) or "r,g,b" relative to the white
    colour_tolerance: 0.3
    cell_mm: 20.0               # occlusion bookkeeping cell
    occlusion_margin_mm: 15.0   # margin around a detected eraser/arm
    baseline_frames: 5          # frames of the clear board at episode start (median)
    erase_success_tcr: 0.95     # EAWM success: at least this fraction erased
