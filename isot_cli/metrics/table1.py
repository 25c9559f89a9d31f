r"""Table I metrics (paper Section V) from trial logs. Formulas: ``docs/metrics.md``.

A trial is given as ``(log, events)``: ``log`` the time series of :class:`isot_cli.trial.collab.Recorder` (``t``
[s], ``wrist`` [m], ``contact_centroid`` [m] in the grasped object's frame), ``events`` the first time [s] of each
named event (``left_home``, ``at_pregrasp``, ``grasp_established``, ``released``, ``manipulation_end`` and the
latency cues).
"""

from __future__ import annotations

import itertools
import math
from typing import Mapping, NamedTuple, Sequence

import numpy as np

#: (name, cue event, response event) of the task coordination latency.
CUES = (("hold_up -> at_pregrasp", "leader_holds_up", "at_pregrasp"),
        ("localized -> grasped", "object_localized", "grasp_established"),
        ("grasped -> lifted", "grasp_established", "lift_done"),
        ("open_palm -> released", "leader_open_palm", "released"),
        ("leader_home -> follower_home", "leader_at_home", "follower_home"))
#: Samples of the normalized-time resampling of the wrist paths.
RESAMPLE = 200

Log = Mapping[str, np.ndarray]


class Approach(NamedTuple):
    dr_m: float  #: |p_p - p_h| [m]
    dtheta_rad: float  #: |wrap(atan2(p_p) - atan2(p_h))| [rad]


def sample_at(log: Log, key: str, t: float) -> np.ndarray:
    """The logged value of ``key`` at the first sample at or after ``t``."""
    i = int(np.searchsorted(log["t"], t - 1e-9))
    return np.asarray(log[key][min(i, len(log["t"]) - 1)])


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def approach_adaptation(log: Log, events: Mapping[str, float]) -> Approach | None:
    """Follower wrist when it leaves home (p_h) and when pregrasp is reached (p_p), robot base frame."""
    if "left_home" not in events or "at_pregrasp" not in events:
        return None
    p_h, p_p = sample_at(log, "wrist", events["left_home"]), sample_at(log, "wrist", events["at_pregrasp"])
    dtheta = abs(wrap(math.atan2(p_p[1], p_p[0]) - math.atan2(p_h[1], p_h[0])))
    return Approach(float(np.linalg.norm(p_p - p_h)), dtheta)


def latency(events: Mapping[str, float]) -> tuple[float | None, dict[str, float | None]]:
    """Sum over the cues of (response time - cue time) [s]; None when a cue or its response never happened."""
    per_cue = {name: (events[response] - events[cue] if cue in events and response in events else None)
               for name, cue, response in CUES}
    values = list(per_cue.values())
    return (None if any(v is None for v in values) else float(sum(values))), per_cue


def grasp_correction(log: Log, events: Mapping[str, float]) -> float | None:
    """Path length [mm] of the contact centroid in the object's frame, grasp established -> release."""
    if "grasp_established" not in events:
        return None
    end = events.get("released", log["t"][-1])
    window = (log["t"] >= events["grasp_established"]) & (log["t"] <= end)
    points = np.asarray(log["contact_centroid"])[window]
    total = 0.0
    for a, b in zip(points[:-1], points[1:]):
        if np.all(np.isfinite(a)) and np.all(np.isfinite(b)):
            total += float(np.linalg.norm(b - a))
    return 1000.0 * total


def wrist_path(log: Log, events: Mapping[str, float], samples: int = RESAMPLE) -> np.ndarray | None:
    """Follower wrist from leaving home to the end of manipulation, resampled on normalized time (samples x 3)."""
    if "left_home" not in events or "manipulation_end" not in events:
        return None
    t = log["t"]
    window = (t >= events["left_home"]) & (t <= events["manipulation_end"])
    if window.sum() < 2:
        return None
    times, wrist = t[window], np.asarray(log["wrist"])[window]
    s = (times - times[0]) / (times[-1] - times[0])
    grid = np.linspace(0.0, 1.0, samples)
    return np.column_stack([np.interp(grid, s, wrist[:, k]) for k in range(3)])


def path_length(path: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def posture_deviation(paths: Sequence[np.ndarray]) -> float | None:
    r"""Cumulative posture deviation [%]: mean over consecutive trials of
    :math:`D_k = 100\,\mathrm{mean}_s\|w_{k+1}(s) - w_k(s)\| / L_k`."""
    values = [100.0 * float(np.mean(np.linalg.norm(b - a, axis=1))) / path_length(a)
              for a, b in zip(paths[:-1], paths[1:]) if path_length(a) > 0]
    return float(np.mean(values)) if values else None


def speed_profile(path: np.ndarray) -> np.ndarray:
    """Wrist speed along a resampled path (per normalized-time step)."""
    return np.linalg.norm(np.diff(path, axis=0), axis=1)


def repeatability(paths: Sequence[np.ndarray]) -> float | None:
    """Task repeatability C in [0, 1]: mean over trial pairs of the Pearson correlation of the wrist speed
    profiles, clipped to [0, 1]."""
    profiles = [speed_profile(p) for p in paths]
    values = []
    for a, b in itertools.combinations(profiles, 2):
        if np.std(a) > 0 and np.std(b) > 0:
            values.append(float(np.clip(np.corrcoef(a, b)[0, 1], 0.0, 1.0)))
    return float(np.mean(values)) if values else None


def _mean(values):
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def _std(values):
    values = [v for v in values if v is not None]
    return float(np.std(values)) if values else None


def trial_metrics(log: Log, events: Mapping[str, float]) -> dict:
    approach = approach_adaptation(log, events)
    total, per_cue = latency(events)
    return {"approach_dr_m": None if approach is None else approach.dr_m,
            "approach_dtheta_rad": None if approach is None else approach.dtheta_rad,
            "latency_s": total, "latency_cues_s": per_cue, "grasp_correction_mm": grasp_correction(log, events)}


def summarize(trials: Sequence[dict], paths: Sequence[np.ndarray]) -> dict:
    """Table I row values over the trials of one task and condition (failed trials excluded from the means)."""
    ok = [t for t in trials if t["success"]]
    cues = {name: _mean([t["latency_cues_s"][name] for t in ok]) for name, _, _ in CUES}
    return {"trials": len(trials), "success_rate": len(ok) / len(trials) if trials else 0.0,
            "approach_dr_mean_m": _mean([t["approach_dr_m"] for t in ok]),
            "approach_dr_std_m": _std([t["approach_dr_m"] for t in ok]),
            "approach_dtheta_mean_rad": _mean([t["approach_dtheta_rad"] for t in ok]),
            "approach_dtheta_std_rad": _std([t["approach_dtheta_rad"] for t in ok]),
            "latency_s": _mean([t["latency_s"] for t in ok]), "latency_cues_s": cues,
            "grasp_correction_mm": _mean([t["grasp_correction_mm"] for t in ok]),
            "posture_deviation_pct": posture_deviation(paths), "repeatability_C": repeatability(paths)}
