import operator

from isot_cli.report.pool import Job, run_jobs


def test_jobs_come_back_in_the_given_order_on_workers_and_inline():
    jobs = [Job(operator.mul, (i, 3), cost=float(i % 3)) for i in range(7)]
    expected = [3 * i for i in range(7)]
    assert run_jobs(jobs, workers=2) == expected  # handed out costliest first, returned in order
    assert run_jobs(jobs, workers=1) == expected
    assert run_jobs([]) == []
