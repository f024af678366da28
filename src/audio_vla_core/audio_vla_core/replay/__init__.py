"""Replaying recorded episodes into a running graph."""
