# run_summary_node: chunks, executed action rate, latencies, observation age and TCR of a run,
# logged (and written as JSON) when the run ends.
run_summary:
  ros__parameters:
    chunk_topic: /policy/action_chunk
    tcr_topic: /tcr/score         # final scores; live ones on <tcr_topic>/live
    summary_path: ""              # JSON summary file ("" = none)
