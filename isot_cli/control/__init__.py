"""The controller: task types, stack compiler, QP resolutions (weighted, lexicographic) and the 1 kHz loop."""
