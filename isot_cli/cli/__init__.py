"""The ``isot`` command line: one module per command; errors are caught and printed here only."""
