"""Perception: turns the simulator's state into the named signals of :mod:`isot_cli.signals`."""
