"""contact_mic."""
