"""QP benchmark: the compiled dense QP (``_kernels.solve``) against maintained solvers, on the QPs of a real trial.

An oracle HRC trial of a task records every QP the stacks hand to the compiled solver (``min ||A x - b||^2 +
rho ||x||^2 s.t. G x <= h``, the weighted stacks and the lexicographic levels' first level). Each recorded QP is then
solved again by the compiled solver and by each maintained solver that is installed (``pip install daqp quadprog
proxsuite``; one that is not is reported as null), in the form that solver takes (``H = 2 (A^T A + rho I)``,
``f = -2 A^T b``), each QP once per pass, three passes, interleaved with a bare ``mj_step`` of the scene so that each
call meets the caches a trial tick leaves (a tight loop of one solver alone flatters every call). Reported: the
median call [us] including the forming of H and f, the largest difference of the solution from the compiled one, the
share of QPs it solved. Then ``--in-trial`` runs the oracle trial ``--pairs`` times with the compiled solver and as
many with the fastest maintained one in its place, interleaved, and reports each run's real-time factor and
``control_us`` and the change of the median factor. One thread per
BLAS / OpenMP pool, as isot's trial workers. Prints, last, one JSON line.
"""

# ruff: noqa: E402  (the thread pools are limited before the libraries are imported)
from __future__ import annotations

import argparse
import importlib.util
import json
import time
from collections.abc import Callable

from isot_cli.trial.engine import limit_threads

limit_threads()

import mujoco
import numpy as np
from trial import bare_steps  # benchmarks/trial.py: the bare mj_step loop

from isot_cli import constants as C
from isot_cli.control import controller as controller_module
from isot_cli.control import qp as qp_module
from isot_cli.kernels import kernels
from isot_cli.models.scene import load_scene, reset_home
from isot_cli.trial.collab import run_trial, trial_setup
from isot_cli.trial.plan import plan_trial
from isot_cli.trial.runner import load_task

Recorded = tuple[np.ndarray | None, np.ndarray | None, float, np.ndarray | None, np.ndarray | None, int]


def hessian(A: np.ndarray | None, b: np.ndarray | None, rho: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """H and f of ``0.5 x^T H x + f^T x`` for ``||A x - b||^2 + rho ||x||^2``."""
    if A is None:
        return 2.0 * rho * np.eye(n), np.zeros(n)
    return 2.0 * (A.T @ A + rho * np.eye(n)), -2.0 * (A.T @ b)


def copy(array: np.ndarray | None) -> np.ndarray | None:
    return None if array is None else array.copy()


def rows(matrix: np.ndarray | None) -> int:
    return 0 if matrix is None else len(matrix)


def compiled(A, b, rho, G, h, n):
    x = np.empty(n)
    return x if kernels.solve(A, b, rho, G, h, x) == kernels.SOLVED else None


def daqp_solver():
    import daqp

    def solve(A, b, rho, G, h, n):
        H, f = hessian(A, b, rho, n)
        if G is None:
            G, h = np.zeros((0, n)), np.zeros(0)
        x, _, flag, _ = daqp.solve(H, f, G, h, np.full(len(h), -1e30), np.zeros(len(h), dtype=np.int32))
        return x if flag == 1 else None

    return solve


def quadprog_solver():
    import quadprog

    def solve(A, b, rho, G, h, n):
        H, f = hessian(A, b, rho, n)
        C_, d = (np.zeros((n, 0)), np.zeros(0)) if G is None else (-G.T, -h)
        try:
            return quadprog.solve_qp(H, -f, np.ascontiguousarray(C_), d, 0)[0]
        except ValueError:
            return None

    return solve


def proxsuite_solver():
    import proxsuite

    def solve(A, b, rho, G, h, n):
        H, f = hessian(A, b, rho, n)
        C_, upper = (None, None) if G is None else (G, h)
        lower = None if G is None else np.full(len(h), -1e20)
        result = proxsuite.proxqp.dense.solve(H, f, None, None, C_, lower, upper, eps_abs=1e-9)
        return result.x if result.info.status == proxsuite.proxqp.PROXQP_SOLVED else None

    return solve


SOLVERS: dict[str, Callable[[], Callable]] = {
    "daqp": daqp_solver,
    "quadprog": quadprog_solver,
    "proxsuite": proxsuite_solver,
}


def oracle_trial(task, recording: list | None = None, replacement: Callable | None = None):
    """One oracle HRC trial: its wall time [s], simulated time [s] and mean stack solve [us]; records the compiled
    solver's QPs into ``recording``, or solves them with ``replacement``."""
    plan = plan_trial(task, "hrc").compiled()
    plan.scene.load()
    original_solve, original_command = qp_module.kernels, controller_module.StackController.command
    spent = [0.0, 0]

    class Kernels:
        def __getattr__(self, name):
            return getattr(kernels, name)

        @staticmethod
        def solve(A, b, rho, G, h, x):
            if recording is not None:  # copies: the stacks' rows live in buffers reused every tick
                recording.append((copy(A), copy(b), rho, copy(G), copy(h), len(x)))
            if replacement is None:
                return kernels.solve(A, b, rho, G, h, x)
            solution = replacement(A, b, rho, G, h, len(x))
            if solution is None:
                return kernels.INFEASIBLE
            x[:] = solution
            return kernels.SOLVED

    def command(self, config, t):
        start = time.perf_counter()
        try:
            return original_command(self, config, t)
        finally:
            spent[0] += time.perf_counter() - start
            spent[1] += 1

    qp_module.kernels = Kernels()
    controller_module.StackController.command = command
    try:
        start = time.perf_counter()
        result = run_trial(plan, trial_setup(task, 0, 0))
        wall = time.perf_counter() - start
    finally:
        qp_module.kernels = original_solve
        controller_module.StackController.command = original_command
    return wall, float(result.log["t"][-1]), 1e6 * spent[0] / spent[1]


def time_calls(solve, qps: list[Recorded], model, data, passes: int = 3) -> tuple[float, list]:
    samples, solutions = [], []
    for p in range(passes):
        for qp in qps:
            mujoco.mj_step(model, data)
            start = time.perf_counter_ns()
            x = solve(*qp)
            samples.append(time.perf_counter_ns() - start)
            if p == 0:
                solutions.append(x)
    return float(np.median(samples)) / 1000.0, solutions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", nargs="?", default=str(C.TASKS_DIR / "bolt_nut.yaml"))
    parser.add_argument("--every", type=int, default=5, help="keep every this many recorded QPs")
    parser.add_argument("--in-trial", action="store_true", help="also run the trial with the fastest solver")
    parser.add_argument("--pairs", type=int, default=3, help="--in-trial: interleaved trials per solver")
    args = parser.parse_args()
    task = load_task(args.task, ["perception.mode=ground_truth"])
    recording: list[Recorded] = []
    oracle_trial(task, recording)
    qps = recording[:: args.every]
    bare = 1e6 * bare_steps(task.scene, 5000)
    model = load_scene(task.scene).model  # each timed call follows an mj_step of the scene
    data = mujoco.MjData(model)
    reset_home(model, data)
    reference_us, reference = time_calls(compiled, qps, model, data)
    constrained = sum(qp[3] is not None for qp in qps)
    out: dict = {
        "task": task.name,
        "qps": len(qps),
        "with_inequalities": constrained,
        "sizes": sorted({(qp[5], rows(qp[0]), rows(qp[3])) for qp in qps})[:3],
        "bare_mj_step_us": round(bare, 2),
        "compiled_us": round(reference_us, 2),
    }
    timings = {}
    for name, make in SOLVERS.items():
        if importlib.util.find_spec(name) is None:
            out[f"{name}_us"] = None
            continue
        solve = make()
        call_us, solutions = time_calls(solve, qps, model, data)
        solved = [(x, y) for x, y in zip(solutions, reference) if x is not None and y is not None]
        timings[name] = (call_us, solve)
        out |= {
            f"{name}_us": round(call_us, 2),
            f"{name}_ratio": round(call_us / reference_us, 2),
            f"{name}_solved": round(len(solved) / max(1, sum(y is not None for y in reference)), 4),
            f"{name}_max_difference": float(f"{max((np.abs(x - y).max() for x, y in solved), default=0.0):.3g}"),
        }
    if args.in_trial and timings:
        name = min(timings, key=lambda k: timings[k][0])
        runs: dict[str, list[tuple[float, float, float]]] = {"compiled": [], name: []}
        for _ in range(args.pairs):  # interleaved: the host's speed drifts
            runs["compiled"].append(oracle_trial(task))
            runs[name].append(oracle_trial(task, replacement=timings[name][1]))
        factors = {k: [simulated / wall for wall, simulated, _ in v] for k, v in runs.items()}
        controls = {k: [control for *_, control in v] for k, v in runs.items()}
        out |= {
            "in_trial_solver": name,
            "trial_real_time_factor": [round(f, 3) for f in factors["compiled"]],
            "trial_control_us": [round(c, 2) for c in controls["compiled"]],
            "in_trial_real_time_factor": [round(f, 3) for f in factors[name]],
            "in_trial_control_us": [round(c, 2) for c in controls[name]],
            "in_trial_factor_change": round(float(np.median(factors[name]) / np.median(factors["compiled"]) - 1), 3),
        }
    out["sizes"] = [list(s) for s in out["sizes"]]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
