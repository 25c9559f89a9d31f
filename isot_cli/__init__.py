"""isot: an experiment runner for the intuitive stack-of-tasks (iSoT) of visuo-tactile human-robot collaboration."""

__version__ = "0.1.0"
