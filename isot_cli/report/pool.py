"""The report's independent renders (the per-run snapshot, detection and tracking figures, the summary plots and the
GIFs) on worker processes, one per core.

Each job is a module-level function and picklable arguments; the workers come from the trial workers' forkserver
(:func:`~isot_cli.trial.engine.worker_context`: no forked OpenGL context, the heavy modules already imported, one
BLAS/OpenMP thread each). A worker's output is
the same file it would write in this process (the renders do not depend on the process), so the report is the
same with one worker or several.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, NamedTuple

from isot_cli.errors import IsotError
from isot_cli.trial.engine import worker_context


class RenderError(IsotError):
    """A render worker died (a crash in the GL stack, the system's OOM killer): what was saved before stays."""


class Job(NamedTuple):
    function: Callable[..., Any]  #: module-level, so that a worker can import it
    args: tuple  #: picklable
    cost: float = 1.0  #: rough duration [s]: the longest jobs are handed out first


def run_renders(jobs: Sequence[Job], workers: int | None = None) -> list[Any]:
    """Every job's result, in the order given. With one worker (or one job) they run in this process, in that
    order; otherwise on ``workers`` processes (default: one per core), the costliest first."""
    workers = min(len(jobs), workers or os.cpu_count() or 1)
    if workers <= 1:
        return [job.function(*job.args) for job in jobs]
    with ProcessPoolExecutor(workers, mp_context=worker_context()) as pool:
        futures = {
            i: pool.submit(jobs[i].function, *jobs[i].args)
            for i in sorted(range(len(jobs)), key=lambda i: -jobs[i].cost)
        }
        try:
            return [futures[i].result() for i in range(len(jobs))]
        except BrokenProcessPool as exc:
            raise RenderError(
                f"a render worker died ({exc}); the runs and their metrics are saved: `isot report DIR` renders again"
            ) from None
