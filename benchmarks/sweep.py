"""Sweep benchmark: trials per second of ``isot sweep`` on 1 and on 2 local workers, and the parallel efficiency.

The same oracle-mode sweep (HHC trials of the bundled bolt-and-nut task by default: the human follower perceives
through the ground-truth instrument, about 1 s per trial on one core) runs twice, each in a fresh sweep directory,
end to end as ``isot sweep`` runs it: worker start-up and stack compilation, the trials, writing trials.jsonl and
summary.json. Efficiency = rate(2) / (2 x rate(1)). Prints, last, one JSON line.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from isot_cli import constants as C
from isot_cli.trial.engine import LocalBackend
from isot_cli.trial.sweep import open_sweep, plan_sweep, run_sweep


def rate(sweep: Path, workers: int, trials: int, out: Path) -> float:
    """Trials per second of the whole sweep on ``workers`` processes."""
    plan = plan_sweep(sweep, trials=trials)
    state = open_sweep(plan, out)
    start = time.perf_counter()
    result = run_sweep(plan, state, LocalBackend(workers), jobs=workers)
    return result.ran / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default=str(C.TASKS_DIR / "bolt_nut.yaml"))
    parser.add_argument("--condition", default="hhc", choices=("hhc", "hrc"))
    parser.add_argument("--trials", type=int, default=40, help="trials per run (one grid point)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        sweep = Path(folder) / "benchmark.yaml"
        sweep.write_text(f"name: benchmark\ntask: {Path(args.task).resolve()}\ncondition: {args.condition}\n"
                         f"set: [perception.mode=ground_truth]\ngrid: {{}}\n")
        one = rate(sweep, 1, args.trials, Path(folder) / "one")
        two = rate(sweep, 2, args.trials, Path(folder) / "two")
    print(json.dumps({"condition": args.condition, "perception": "ground_truth", "trials": args.trials,
                      "trials_per_s_1": round(one, 3), "trials_per_s_2": round(two, 3),
                      "speedup": round(two / one, 3), "parallel_efficiency": round(two / (2 * one), 3)}))


if __name__ == "__main__":
    main()
