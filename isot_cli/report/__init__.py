"""Reports from saved runs: Table I in Markdown and the figures, never from the simulator."""
