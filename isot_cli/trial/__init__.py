"""Simulation runs: the reach trial (and, later, the collaborative trials)."""
