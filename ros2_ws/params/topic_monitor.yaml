# topic_monitor_node: rates, gaps and bandwidth of any topics (serialized subscriptions).
topic_monitor:
  ros__parameters:
    topics: []                    # required: the topics to watch
    expected_rates: []            # one per topic (0 = no expectation), or none
    rate_tolerance: 0.9           # WARN below this fraction of the expected rate
    report_period: 1.0            # s between /diagnostics reports and summary writes
    summary_path: ""              # JSON summary file ("" = none)
