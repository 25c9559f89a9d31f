r"""The fusion comparison's metrics (docs/fusion.md, "Metrics"), per trial from its simulated time series, and per
arm and task with intervals; the findings say which topology wins on what, from the paired trials' differences.

Per trial, over the samples in the manipulate state(s) (both pads' contact forces from the simulator, not the
estimate):

* ``slip_events_per_s``: onsets of a friction-cone violation, :math:`\lVert f_{t,p}\rVert > \mu f_{n,p}` on either
  pad (a pad without normal force counts), per second of manipulation [1/s];
* ``contact_force_error_peak_n`` / ``_rms_n``: the grip-force task's error :math:`f_d - \min_p f_{n,p}`, its
  commanded :math:`f_d` against the true normal force of the weaker pad [N];
* ``lateral_load_peak_n``: the largest horizontal force :math:`\lVert(\chi_{f,x}, \chi_{f,y})\rVert` the hand
  exerts on the object [N], what the hybrid and shared arms' force task drives to zero;
* ``manipulate_s``: the time spent in the manipulate state(s) [s].

The run's Table I metrics give ``grasp_correction_mm`` and ``latency_s``; ``success_rate`` its Wilson interval.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from isot_cli.metrics.statistics import Interval, bootstrap_interval, wilson_interval

#: The compared values: key -> (label, unit, which way is better).
FUSION_VALUES: dict[str, tuple[str, str, str]] = {
    "success_rate": ("Success", "-", "higher"),
    "grasp_correction_mm": ("Grasp correction", "mm", "lower"),
    "slip_events_per_s": ("Slip events per second of manipulation", "1/s", "lower"),
    "contact_force_error_peak_n": ("Peak contact-force error", "N", "lower"),
    "contact_force_error_rms_n": ("RMS contact-force error", "N", "lower"),
    "lateral_load_peak_n": ("Peak lateral load on the object", "N", "lower"),
    "latency_s": ("Latency", "s", "lower"),
    "manipulate_s": ("Manipulate phase", "s", "lower"),
}
#: The values each trial's log gives (the others come from the run's Table I metrics).
LOG_VALUES = ("slip_events_per_s", "contact_force_error_peak_n", "contact_force_error_rms_n", "lateral_load_peak_n")


def trial_fusion_metrics(log: Mapping[str, np.ndarray], manipulate: Sequence[int], mu: float) -> dict[str, float]:
    """The per-trial values of the module docstring from one trial's time series ``log``; ``manipulate``: the
    state indices of the manipulate state(s); ``mu``: the friction-cone criterion's coefficient. NaN for a value
    with no manipulation."""
    nan = dict.fromkeys((*LOG_VALUES, "manipulate_s"), float("nan"))
    if not len(log.get("t", ())):
        return nan
    t = log["t"]
    inside = np.isin(log["state"], manipulate)
    if not inside.any():
        return nan
    period = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    duration = float(inside.sum()) * period
    normal = log["pad_normal"][inside]
    shear = np.linalg.norm(log["pad_tangential"][inside], axis=2)
    violated = ((normal <= 0.0) | (shear > mu * normal)).any(axis=1)
    onsets = int(violated[0]) + int(np.count_nonzero(violated[1:] & ~violated[:-1]))
    desired = log["grip_force_task"][inside, 0]
    error = desired - normal.min(axis=1)
    error = error[np.isfinite(error)]
    lateral = np.linalg.norm(log["hand_force"][inside, :2], axis=1)
    return {
        "slip_events_per_s": onsets / duration,
        "contact_force_error_peak_n": float(np.abs(error).max()) if len(error) else float("nan"),
        "contact_force_error_rms_n": float(np.sqrt(np.mean(error**2))) if len(error) else float("nan"),
        "lateral_load_peak_n": float(lateral.max()),
        "manipulate_s": duration,
    }


def _interval(interval: Interval | None) -> list[float] | None:
    return None if interval is None else [interval.lo, interval.hi]


def fusion_cell(rows: Sequence[Mapping], label: str) -> dict:
    """One arm and task: each value's mean over the successful trials' ``rows`` (a trial's Table I row merged
    with its :func:`trial_fusion_metrics`), its 95 % bootstrap interval (seeded by ``label`` and the key) and n;
    the success rate with its Wilson interval."""
    successes = sum(bool(r["success"]) for r in rows)
    cell: dict = {
        "trials": len(rows),
        "success_rate": successes / len(rows) if rows else None,
        "success_rate_ci95": _interval(wilson_interval(successes, len(rows))),
        "success_rate_n": len(rows),
        "failures": [{"index": r["index"], "failure": r["failure"]} for r in rows if not r["success"]],
    }
    for key in FUSION_VALUES:
        if key == "success_rate":
            continue
        values = [float(r[key]) for r in rows if r["success"] and r.get(key) is not None and np.isfinite(float(r[key]))]
        cell[key] = float(np.mean(values)) if values else None
        cell[key + "_ci95"] = _interval(bootstrap_interval(values, seed=f"{label}/{key}"))
        cell[key + "_n"] = len(values)
    return cell


def _paired(rows_a: Sequence[Mapping], rows_b: Sequence[Mapping], key: str, label: str) -> dict | None:
    """The mean paired difference a - b of ``key`` over the trials both arms completed (trial k of both saw the same
    object pose and leader draw), with its 95 % bootstrap interval and n; None with fewer than two pairs."""
    b_by_index = {r["index"]: r for r in rows_b}
    pairs = [
        float(a[key]) - float(b[key])
        for a in rows_a
        if (b := b_by_index.get(a["index"])) is not None
        and a["success"]
        and b["success"]
        and a.get(key) is not None
        and b.get(key) is not None
        and np.isfinite(float(a[key]))
        and np.isfinite(float(b[key]))
    ]
    interval = bootstrap_interval(pairs, seed=label)
    if interval is None:
        return None
    return {"difference": float(np.mean(pairs)), "ci95": [interval.lo, interval.hi], "n": len(pairs)}


def fusion_findings(
    rows: Mapping[str, Mapping[str, Sequence[Mapping]]], cells: Mapping[str, Mapping[str, Mapping]]
) -> list[dict]:
    """Per value (but success) and task, from each arm's per-trial ``rows`` (arm -> task -> rows, as
    :func:`fusion_cell` takes them) and their ``cells`` (arm -> task -> :func:`fusion_cell`): every pair of arms'
    paired difference (:func:`_paired`); an arm *beats* another when the difference's interval lies wholly on the
    better side of 0; the ranking by mean, best first, equal means tied; the winner, the arm that beats every other
    (None when the trials do not decide it)."""
    arms = list(rows)
    tasks = list(next(iter(rows.values()))) if rows else []
    findings = []
    for key, (_, _, better) in FUSION_VALUES.items():
        if key == "success_rate":
            continue
        for task in tasks:
            present = [a for a in arms if cells[a][task][key] is not None]
            pairs: list[dict] = []
            beats: dict[str, list[str]] = {a: [] for a in present}
            for i, a in enumerate(present):
                for b in present[i + 1 :]:
                    paired = _paired(rows[a][task], rows[b][task], key, f"{a}-{b}/{task}/{key}")
                    if paired is None:
                        continue
                    pairs.append({"arms": [a, b]} | paired)
                    lo, hi = paired["ci95"]
                    a_better = hi < 0.0 if better == "lower" else lo > 0.0
                    b_better = lo > 0.0 if better == "lower" else hi < 0.0
                    if a_better:
                        beats[a].append(b)
                    elif b_better:
                        beats[b].append(a)
            ranked = sorted(present, key=lambda a: cells[a][task][key], reverse=better == "higher")
            winner = next((a for a in ranked if len(present) > 1 and len(beats[a]) == len(present) - 1), None)
            ranking = [[a, cells[a][task][key]] for a in ranked]
            findings.append(
                {"value": key, "task": task, "ranking": ranking, "winner": winner, "beats": beats, "pairs": pairs}
            )
    return findings
