"""Parameters of the core: files, times, units, box, output (filled in by the foundation)."""
