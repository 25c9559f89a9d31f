"""Reports from saved runs: Table I in Markdown (``markdown``), the figures (``figures``), the videos (``video``) and
the report of a sweep (``sweep``), from the files of a run or sweep directory, never by running a trial again."""
