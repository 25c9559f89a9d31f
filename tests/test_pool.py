import operator
import os

import pytest

from isot_cli.report.pool import Job, RenderError, run_renders


def test_jobs_come_back_in_the_given_order_on_workers_and_inline():
    jobs = [Job(operator.mul, (i, 3), cost=float(i % 3)) for i in range(7)]
    expected = [3 * i for i in range(7)]
    assert run_renders(jobs, workers=2) == expected  # handed out costliest first, returned in order
    assert run_renders(jobs, workers=1) == expected
    assert run_renders([]) == []


def test_a_worker_that_dies_is_one_error_naming_what_to_do():
    """A render worker killed mid-job (os._exit: as by a GL crash or the OOM killer) is a RenderError, which the CLI
    prints as one line, not a BrokenProcessPool traceback."""
    with pytest.raises(RenderError, match="isot report DIR"):
        run_renders([Job(os._exit, (3,)), Job(os._exit, (3,))], workers=2)
