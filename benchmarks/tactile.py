"""Tactile benchmark: the tactile force map's cost per control tick against a bare ``mj_step``, in one process and
one run.

(a) bare ``mj_step`` of the bolt-and-nut scene as a pipeline-mode trial builds it (sensor timing of the task file);
(b) bare ``mj_step`` of the tactile rig of ``isot train tactile`` (the Panda alone) holding the box, 4 mm squeeze;
(c) :meth:`~isot_cli.perception.tactile.TactilePerception.estimate` on that grasp (marker sensors -> skin
deflection -> MLP -> Eq. 12), the map fitted from the shipped dataset, once after each step of (b), as a trial
calls it once per tick. The grasp settles for 250 steps first. Prints, last, one JSON line of medians in
microseconds, ``ratio`` = c / a (what the map adds to a trial's physics tick) and ``ratio_rig`` = c / b.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.models.scene import load_scene, reset_home
from isot_cli.perception.tactile import TactilePerception, load_tactile_model
from isot_cli.perception.tactile_training import OBJECTS, SETTLE_STEPS, Grasp
from isot_cli.trial.plan import sensor_timing
from isot_cli.trial.runner import load_task

TASK = C.TASKS_DIR / "bolt_nut.yaml"
OBJECT = next(o for o in OBJECTS if o.name == "box")
SQUEEZE = 0.004  #: commanded opening below the box's half width [m]


def bench_scene_step(ticks: int) -> np.ndarray:
    """(a) Step durations [us] of the trial scene."""
    task = load_task(TASK)
    model = load_scene(task.scene, timing=sensor_timing(task.perception)).model
    data = mujoco.MjData(model)
    reset_home(model, data)
    samples = np.empty(ticks)
    for i in range(ticks):
        start = time.perf_counter_ns()
        mujoco.mj_step(model, data)
        samples[i] = time.perf_counter_ns() - start
    return samples / 1000.0


def bench_grasp(ticks: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(b) and (c): step and estimate durations [us] per tick of a held grasp, and the mean estimated normal force
    of both pads [N] (the grasp holds: the map sees a loaded skin)."""
    grasp = Grasp(OBJECT, SQUEEZE)
    grasp.step(SETTLE_STEPS)
    perception = TactilePerception(grasp.model, force_map=load_tactile_model())
    perception.estimate(grasp.data)
    steps, estimates, normal = np.empty(ticks), np.empty(ticks), 0.0
    for i in range(ticks):
        start = time.perf_counter_ns()
        mujoco.mj_step(grasp.model, grasp.data)
        middle = time.perf_counter_ns()
        pads = perception.estimate(grasp.data)
        estimates[i] = time.perf_counter_ns() - middle
        steps[i] = middle - start
        normal += pads[0].normal + pads[1].normal
    return steps / 1000.0, estimates / 1000.0, normal / (2 * ticks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000, help="ticks per series (>= 1000)")
    args = parser.parse_args()
    ticks = max(args.ticks, 1000)
    scene = bench_scene_step(ticks)
    rig, estimate, normal = bench_grasp(ticks)
    medians = {
        "tactile_estimate_us": float(np.median(estimate)),
        "mj_step_us": float(np.median(scene)),
        "mj_step_rig_us": float(np.median(rig)),
    }
    result = {k: round(v, 2) for k, v in medians.items()}
    result |= {
        "ratio": round(medians["tactile_estimate_us"] / medians["mj_step_us"], 3),
        "ratio_rig": round(medians["tactile_estimate_us"] / medians["mj_step_rig_us"], 3),
        "tactile_estimate_p95_us": round(float(np.percentile(estimate, 95)), 2),
        "grip_normal_n": round(normal, 2),
        "ticks": ticks,
        "scene": "bolt_nut",
        "object": OBJECT.name,
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
