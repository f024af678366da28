"""Running the policy on live streams: observation assembly, staleness, inference worker."""
