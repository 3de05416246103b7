"""Support of every layer: atomic and settings files, owned output folders, child processes."""
