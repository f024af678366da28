"""Recorded episodes written out in other projects' dataset formats (``lerobot``)."""
