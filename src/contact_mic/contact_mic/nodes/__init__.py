"""Executables of contact_mic."""
