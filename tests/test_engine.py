"""The trial engine's backends: a worker that dies is replaced and its trial retried once, then recorded
``worker died``; the other workers' trials are not disturbed (no simulation: the jobs' tasks are invalid, so each
trial is an instant ``exception`` result, and the job's ``finish`` kills its worker)."""

import functools
import os
import signal
import sys

import pytest

from isot_cli.errors import InputError
from isot_cli.trial.engine import WORKER_DIED, LocalBackend, TrialJob, make_backend, run_trial_jobs


def _die_once(job, result, marker):
    """Kill this worker the first time (the marker file records it), then report where the trial ran."""
    if not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return ("ran", job.index, os.getpid())


def _die_in_worker(job, result, parent):
    """Kill every worker that runs the job (the engine applies ``finish`` in the parent to a dead worker's job)."""
    if os.getpid() != parent:
        os.kill(os.getpid(), signal.SIGKILL)
    return ("recorded", job.index, result.failure)


def _where(job, result):
    return ("ran", job.index, os.getpid(), result.failure)


def _jobs(tmp_path):
    die_once = functools.partial(_die_once, marker=str(tmp_path / "killed-once"))
    die_always = functools.partial(_die_in_worker, parent=os.getpid())
    return [
        TrialJob("run", "not a task", "hhc", 0, 0, finish=die_once),
        TrialJob("run", "not a task", "hhc", 1, 0, finish=die_always),
        TrialJob("run", "not a task", "hhc", 2, 0, finish=_where),
    ]


def _check(results, tmp_path):
    by_index = {item.job.index: item.result for item in results}
    assert (tmp_path / "killed-once").exists()
    assert by_index[0][:2] == ("ran", 0) and by_index[0][2] != os.getpid()  # retried in a fresh worker
    assert by_index[1] == ("recorded", 1, WORKER_DIED)  # died twice: recorded, the run goes on
    assert by_index[2][:2] == ("ran", 2) and by_index[2][3].startswith("exception: ValidationError")


def test_local_backend_retries_a_killed_workers_trial_once(tmp_path):
    results = []
    run_trial_jobs(_jobs(tmp_path), 2, results.append, LocalBackend(2))
    assert len(results) == 3
    _check(results, tmp_path)


def test_unknown_backend_and_address_without_ray():
    with pytest.raises(InputError) as info:
        make_backend("rey")
    assert "did you mean 'ray'?" in str(info.value)
    with pytest.raises(InputError) as info:
        make_backend("local", 2, "10.0.0.1:6379")
    assert "only for --backend ray" in str(info.value)


@pytest.mark.slow
def test_ray_backend_retries_a_killed_workers_trial_once(tmp_path):
    ray = pytest.importorskip("ray")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the Ray workers do not import tests/
    results = []
    run_trial_jobs(_jobs(tmp_path), 2, results.append, make_backend("ray", 2))
    assert len(results) == 3 and not ray.is_initialized()
    _check(results, tmp_path)
