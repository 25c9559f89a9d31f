"""Kernel benchmark: compiled geometry and contact kernels against MuJoCo's own functions, on a real trial's inputs.

An oracle HRC trial of a task records the inputs of two compiled kernels as the trial calls them:

* ``_kernels.pad_contacts`` (the pads' contact sums, every tick of the grasp): against the same sums from MuJoCo's
  ``mj_contactForce`` called per contact of the pads plus the rotation into the base frame, in Python (what
  ``GraspContacts.measure`` did before it was compiled);
* ``_kernels.capsule_pairs`` (the robot capsules against the human's, every 10th tick): against MuJoCo's
  ``mj_geomDistance`` of the same number of capsule pairs (a lower bound of what it would cost: the capsules
  are placed once, in a scene of two capsules, where the trial would have to place the robot's each evaluation).

Each recorded call is repeated, interleaved with a bare ``mj_step`` of the scene (the caches a tick leaves), and the
median call [us] is reported for both sides, with their ratio and the bare ``mj_step``. One thread per BLAS / OpenMP
pool, as isot's trial workers. Prints, last, one JSON line.
"""

# ruff: noqa: E402  (the thread pools are limited before the libraries are imported)
from __future__ import annotations

import argparse
import copy
import json
import time

from isot_cli.trial.engine import limit_threads

limit_threads()

import mujoco
import numpy as np
from trial import bare_steps  # benchmarks/trial.py: the bare mj_step loop

from isot_cli import constants as C
from isot_cli.control.constraints import distance as distance_module
from isot_cli.kernels import kernels
from isot_cli.models.scene import load_scene, reset_home
from isot_cli.perception import contacts as contacts_module
from isot_cli.trial.collab import run_trial, trial_setup
from isot_cli.trial.plan import plan_trial
from isot_cli.trial.runner import load_task

TWO_CAPSULES = """
<mujoco>
  <worldbody>
    <geom name="a" type="capsule" fromto="0 0 0 0 0 0.3" size="0.05"/>
    <geom name="b" type="capsule" fromto="0.2 0 0 0.2 0.1 0.3" size="0.04"/>
  </worldbody>
</mujoco>
"""


def record(task) -> tuple[list, list]:
    """The (MjData copy, GraspContacts) of pad_contacts calls every 20 ms while both pads touch the object (at most
    100), and every capsule_pairs call's inputs, of one oracle trial."""
    pads, capsules = [], []
    measure = contacts_module.GraspContacts.measure
    pairs = distance_module.HumanDistanceConstraint._pairs

    def measured(self, data):
        out = measure(self, data)
        touching = all(p.normal > 0.0 for p in out)
        if touching and len(pads) < 100 and int(data.time * 1000) % 20 == 0:  # every 20 ms of the grasp
            pads.append((copy.copy(data), self))
        return out

    def paired(self, config, within):
        out = pairs(self, config, within)
        capsules.append((self._frames.copy(), self._capsules.copy(), self._obstacles.copy(), within))
        return out

    contacts_module.GraspContacts.measure = measured
    distance_module.HumanDistanceConstraint._pairs = paired
    try:
        plan = plan_trial(task, "hrc").compiled()
        plan.scene.load()
        run_trial(plan, trial_setup(task, 0, 0))
    finally:
        contacts_module.GraspContacts.measure = measure
        distance_module.HumanDistanceConstraint._pairs = pairs
    return pads, capsules


def contact_force_sums(grasp, data) -> np.ndarray:
    """What pad_contacts computes, by mj_contactForce per contact in Python: per pad its normal force, its
    tangential force in the base frame and the normal-weighted position sum."""
    out, wrench = np.zeros((len(grasp.pads), 7)), np.empty(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        pad = grasp._pair_pad[contact.geom[0], contact.geom[1]]
        if pad < 0:
            continue
        mujoco.mj_contactForce(grasp.model, data, i, wrench)
        frame = contact.frame.reshape(3, 3)
        out[pad, 0] += wrench[0]
        out[pad, 1:4] += frame[1:].T @ wrench[1:3]
        out[pad, 4:7] += wrench[0] * contact.pos
    return out


def median_call(calls, step) -> float:
    samples = []
    for _ in range(3):
        for call in calls:
            step()
            start = time.perf_counter_ns()
            call()
            samples.append(time.perf_counter_ns() - start)
    return float(np.median(samples)) / 1000.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", nargs="?", default=str(C.TASKS_DIR / "bolt_nut.yaml"))
    args = parser.parse_args()
    task = load_task(args.task, ["perception.mode=ground_truth"])
    pads, capsules = record(task)
    bare = 1e6 * bare_steps(task.scene, 5000)
    model = load_scene(task.scene).model  # each timed call follows an mj_step of the scene
    data = mujoco.MjData(model)
    reset_home(model, data)

    def step():
        mujoco.mj_step(model, data)

    def compiled_pads(grasp, recorded):
        return lambda: grasp.measure(recorded)

    def mujoco_pads(grasp, recorded):
        return lambda: contact_force_sums(grasp, recorded)

    agreement = max(
        float(
            np.abs(
                np.array([[p.normal, *p.tangential] for p in grasp.measure(recorded)])
                - contact_force_sums(grasp, recorded)[:, :4]
            ).max()
        )
        for recorded, grasp in pads
    )
    pads_compiled = median_call([compiled_pads(g, d) for d, g in pads], step)
    pads_mujoco = median_call([mujoco_pads(g, d) for d, g in pads], step)

    def compiled_pairs(frames, caps, obstacles, within):
        out = np.empty((len(caps) * len(obstacles), kernels.PAIR_COLUMNS))
        return lambda: kernels.capsule_pairs(frames, caps, obstacles, within, out)

    pair_model = mujoco.MjModel.from_xml_string(TWO_CAPSULES)
    pair_data = mujoco.MjData(pair_model)
    mujoco.mj_forward(pair_model, pair_data)
    fromto = np.empty(6)

    def mujoco_pairs(frames, caps, obstacles, within):
        count = len(caps) * len(obstacles)

        def call():
            for _ in range(count):
                mujoco.mj_geomDistance(pair_model, pair_data, 0, 1, within, fromto)

        return call

    sample = capsules[:: max(1, len(capsules) // 200)]
    pairs_compiled = median_call([compiled_pairs(*c) for c in sample], step)
    pairs_mujoco = median_call([mujoco_pairs(*c) for c in sample], step)
    print(
        json.dumps(
            {
                "task": task.name,
                "bare_mj_step_us": round(bare, 2),
                "pad_contacts_calls": len(pads),
                "pad_contacts_contacts_median": int(np.median([d.ncon for d, _ in pads])) if pads else 0,
                "pad_contacts_us": round(pads_compiled, 2),
                "mj_contactForce_loop_us": round(pads_mujoco, 2),
                "pad_contacts_ratio": round(pads_mujoco / pads_compiled, 2),
                "pad_contacts_max_difference_n": float(f"{agreement:.3g}"),
                "capsule_pairs_calls": len(sample),
                "capsule_pairs_pairs": int(len(sample[0][1]) * len(sample[0][2])) if sample else 0,
                "capsule_pairs_us": round(pairs_compiled, 2),
                "mj_geomDistance_us": round(pairs_mujoco, 2),
                "capsule_pairs_ratio": round(pairs_mujoco / pairs_compiled, 2),
            }
        )
    )


if __name__ == "__main__":
    main()
