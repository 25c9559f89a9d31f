"""Simulation runs: the trial plan (``plan``), the collaborative trial (``collab``) and the reach trial (``reach``),
the trial engine that runs them in worker processes (``engine``), run directories (``runner``), sweeps (``sweep``)
and the replay of a saved trial (``replay``)."""
