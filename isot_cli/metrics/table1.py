r"""Table I metrics (paper Section V) from trial logs. Definitions, with the paper's sentences: ``docs/metrics.md``;
log keys: ``docs/logs.md``.

A trial is given as ``(log, events, transitions)``: ``log`` the time series of
:class:`isot_cli.trial.collab.Recorder` (``t`` [s], ``wrist`` [m], ``follower_origin`` [m], ``leader_gestures``,
``signal_*``, ``contact_centroid`` [m] in the grasped object's frame), ``events`` the first time [s] of each named
event of ``trial_NNNN.json`` (``left_home``, ``object_localized``, ``at_pregrasp``, ``grasp_established``,
``lift_done``, ``released``, ``manipulation_end``, ``follower_home``), ``transitions`` its state transitions
(``time``, ``from``, ``to``, state names). The metrics go by the states' kinds (``kinds``: the task's state name ->
its ``kind``), not their names, so a task whose states are named otherwise is measured alike.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

from isot_cli.metrics.statistics import bootstrap_interval, wilson_interval

#: The latency windows along the trial, in order: (name, the kind of the follower's state whose wrist movement is
#: the response; None: the response is not a movement).
WINDOWS = (
    ("hold_up -> reach", "pregrasp"),
    ("localized -> grasp", "grasp"),
    ("contact -> lift", "manipulate"),
    ("open_palm -> release", None),
    ("leader_home -> return", "home"),
)
#: The leader's gestures, the columns of the logged ``leader_gestures``.
GESTURES = ("holding_up", "open_palm", "at_home")
#: Wrist speed at which a response movement has started [m/s].
ONSET_SPEED = 0.005
#: Tolerance of event times against sample times: trial_NNNN.json rounds them to 1 ns [s].
EPS = 1e-9
#: Samples of the normalized-time resampling of the wrist paths.
RESAMPLE = 200
#: Task repeatability: RMS distance between two wrist paths, as a fraction of their mean length, at which C = 1/e.
REPEATABILITY_SCALE = 0.1
#: Fewest successful trials for an interval of a set-level metric (posture deviation, C): two give one pair only.
MIN_SET_TRIALS = 3
#: The Table I values of a summary, each with ``<key>_n`` and ``<key>_ci95``.
VALUES = (
    "success_rate",
    "approach_dr_mean_m",
    "approach_dr_std_m",
    "approach_dtheta_mean_rad",
    "approach_dtheta_std_rad",
    "latency_s",
    "motion_s",
    "grasp_correction_mm",
    "posture_deviation_pct",
    "repeatability_C",
)

Log = Mapping[str, np.ndarray]
#: A task's state name -> its kind (``StateSpec.kind``); a name missing from it is its own kind.
Kinds = Mapping[str, str]


class Approach(NamedTuple):
    dr_m: float  #: |q_p - q_h| [m]
    dtheta_rad: float  #: angle between q_h and q_p [rad]


class Latency(NamedTuple):
    lag_s: float | None  #: sum of the response lags, cue -> onset of the response [s]
    motion_s: float | None  #: sum of the motion durations, onset -> completion [s]
    lags: dict[str, float | None]  #: per window [s]
    motions: dict[str, float | None]  #: per movement window [s]


def sample_index(log: Log, t: float) -> int:
    """The first sample at or after ``t``."""
    return min(int(np.searchsorted(log["t"], t - EPS)), len(log["t"]) - 1)


def between(t: np.ndarray, start: float, end: float) -> np.ndarray:
    """The samples in [start, end]."""
    return (t >= start - EPS) & (t <= end + EPS)


def sample_at(log: Log, key: str, t: float) -> np.ndarray:
    """The logged value of ``key`` at the first sample at or after ``t``."""
    return np.asarray(log[key][sample_index(log, t)])


def follower_wrist(log: Log, t: float) -> np.ndarray:
    """The follower's wrist at ``t`` in its own base frame (origin ``follower_origin``, world axes; the world origin
    when the log has no ``follower_origin``) [m]."""
    origin = sample_at(log, "follower_origin", t) if "follower_origin" in log else np.zeros(3)
    return sample_at(log, "wrist", t) - origin


def approach_adaptation(log: Log, events: Mapping[str, float]) -> Approach | None:
    """Follower wrist when it leaves home (q_h) and when pregrasp is reached (q_p), in the follower's base frame:
    Δr = |q_p - q_h|, Δθ = the angle between q_h and q_p seen from the base origin (for a human's hanging wrist,
    straight below the shoulder, an azimuth about the shoulder would be undefined)."""
    if "left_home" not in events or "at_pregrasp" not in events:
        return None
    q_h, q_p = follower_wrist(log, events["left_home"]), follower_wrist(log, events["at_pregrasp"])
    dtheta = math.atan2(float(np.linalg.norm(np.cross(q_h, q_p))), float(q_h @ q_p))
    return Approach(float(np.linalg.norm(q_p - q_h)), dtheta)


def gesture(log: Log, name: str) -> np.ndarray:
    """The leader's gesture ``name`` (0/1) per sample: the ground-truth instrument's ``leader_gestures``, or the
    follower's perceived ``signal_leader_<name>`` in logs without it."""
    if "leader_gestures" in log:
        return np.asarray(log["leader_gestures"])[:, GESTURES.index(name)]
    return np.asarray(log["signal_leader_" + name])


def first_true(log: Log, values: np.ndarray, after: float | None = 0.0) -> float | None:
    """First sample time at or after ``after`` where ``values`` > 0.5; None when never (or ``after`` is None)."""
    if after is None:
        return None
    hits = np.flatnonzero((np.asarray(values) > 0.5) & (log["t"] >= after - EPS))
    return float(log["t"][hits[0]]) if len(hits) else None


def contact_start(log: Log, events: Mapping[str, float]) -> float | None:
    """Start of the two-pad contact that the (first) transition into a manipulate state followed: the rising edge of
    ``signal_grasp_established`` before it; the transition itself in logs without the signal."""
    if "grasp_established" not in events:
        return None
    if "signal_grasp_established" not in log:
        return events["grasp_established"]
    touching = np.asarray(log["signal_grasp_established"]) > 0.5
    i = sample_index(log, events["grasp_established"])
    while i > 0 and touching[i - 1]:
        i -= 1
    return float(log["t"][i])


def state_kinds(task: Mapping | None) -> dict[str, str]:
    """:data:`Kinds` of a task as a run records it (``manifest.json``'s ``config``); {} without one (a name is then
    its own kind, as in the bundled tasks)."""
    states = (task or {}).get("states") or {}
    return {name: state["kind"] for name, state in states.items() if "kind" in state}


def state_visit(
    transitions: Sequence[Mapping], kind: str, after: float, kinds: Kinds | None = None
) -> tuple[float, float] | None:
    """(entry, exit) times [s] of the first visit to a state of ``kind`` entered at or after ``after`` (exit: inf if
    never left); None when there is none."""
    kinds = kinds or {}

    def of(name: str) -> str:
        return kinds.get(name, name)

    entry = next((tr["time"] for tr in transitions if of(tr["to"]) == kind and tr["time"] >= after - EPS), None)
    if entry is None:
        return None
    return entry, next((tr["time"] for tr in transitions if of(tr["from"]) == kind and tr["time"] > entry), math.inf)


def movement_onset(log: Log, start: float, end: float) -> float:
    """When the follower's wrist movement of [start, end] starts [s]: from the sample of peak wrist speed back
    over the samples at or above ONSET_SPEED; ``start`` when the wrist never reaches ONSET_SPEED."""
    t, i0, i1 = log["t"], sample_index(log, start), sample_index(log, end)
    wrist = np.asarray(log["wrist"])[i0 : i1 + 1]
    speed = np.linalg.norm(np.diff(wrist, axis=0), axis=1) / np.diff(t[i0 : i1 + 1])  # sample i0 + k -> i0 + k + 1
    if len(speed) == 0 or speed.max() < ONSET_SPEED:
        return start
    k = int(np.argmax(speed))
    while k > 0 and speed[k - 1] >= ONSET_SPEED:
        k -= 1
    return max(float(t[i0 + k]), start)


def latency(
    log: Log, events: Mapping[str, float], transitions: Sequence[Mapping], kinds: Kinds | None = None
) -> Latency:
    """Response lags and motion durations over consecutive, disjoint windows [cue, onset, completion]; a cue that
    comes before the previous window's completion counts from that completion. The onset is sought in the first
    visit to a state of the response's kind after the cue. A window whose cue or completion never happened is None,
    and so are the sums."""
    palm = first_true(log, gesture(log, "open_palm"), events.get("grasp_established"))
    contact = contact_start(log, events)
    windows = (
        (first_true(log, gesture(log, "holding_up")), events.get("at_pregrasp")),
        (events.get("object_localized"), contact),
        (contact, events.get("lift_done")),
        (palm, events.get("released")),
        (first_true(log, gesture(log, "at_home"), palm), events.get("follower_home")),
    )
    lags, motions = {}, {}
    cursor = -math.inf
    for (name, kind), (cue, done) in zip(WINDOWS, windows):
        lag = motion = None
        if cue is not None and done is not None and done >= max(cue, cursor):
            cue = max(cue, cursor)
            onset = done
            if kind is not None:
                visit = state_visit(transitions, kind, cue, kinds) or (cue, done)
                onset = min(movement_onset(log, max(cue, visit[0]), min(done, visit[1])), done)
            lag, motion = onset - cue, done - onset
        if done is not None:
            cursor = max(cursor, done)
        lags[name] = lag
        if kind is not None:
            motions[name] = motion
    return Latency(_total(lags.values()), _total(motions.values()), lags, motions)


def _total(values) -> float | None:
    values = list(values)
    return None if any(v is None for v in values) else float(sum(values))


def grasp_correction(log: Log, events: Mapping[str, float]) -> float | None:
    """Path length [mm] of the contact centroid in the object's frame, grasp established -> release."""
    if "grasp_established" not in events:
        return None
    end = events.get("released", log["t"][-1])
    window = between(log["t"], events["grasp_established"], end)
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
    window = between(t, events["left_home"], events["manipulation_end"])
    if window.sum() < 2:
        return None
    times, wrist = t[window], np.asarray(log["wrist"])[window]
    s = (times - times[0]) / (times[-1] - times[0])
    grid = np.linspace(0.0, 1.0, samples)
    return np.column_stack([np.interp(grid, s, wrist[:, k]) for k in range(3)])


def path_length(path: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def deviation_matrix(paths: Sequence[np.ndarray]) -> np.ndarray:
    r""":math:`D_{ij} = 100\,\mathrm{mean}_s\|w_j(s) - w_i(s)\| / L_i` [%] (NaN when :math:`L_i = 0`)."""
    n = len(paths)
    out = np.full((n, n), np.nan)
    for i, a in enumerate(paths):
        if path_length(a) > 0:
            for j, b in enumerate(paths):
                out[i, j] = 100.0 * float(np.mean(np.linalg.norm(b - a, axis=1))) / path_length(a)
    return out


def consistency_matrix(paths: Sequence[np.ndarray]) -> np.ndarray:
    r""":math:`C_{ij} = \exp(-\mathrm{RMS}_s\|w_i(s) - w_j(s)\| / (\lambda\,(L_i + L_j) / 2))`, λ =
    REPEATABILITY_SCALE (NaN when both paths have zero length)."""
    n = len(paths)
    out = np.full((n, n), np.nan)
    for i, a in enumerate(paths):
        for j, b in enumerate(paths):
            scale = REPEATABILITY_SCALE * 0.5 * (path_length(a) + path_length(b))
            if scale > 0:
                out[i, j] = math.exp(-math.sqrt(float(np.mean(np.sum((a - b) ** 2, axis=1)))) / scale)
    return out


def _mean_over(matrix: np.ndarray, a: np.ndarray, b: np.ndarray) -> float | None:
    """Mean of ``matrix[a, b]`` over the entries with a != b (different trials) and a finite value."""
    values = matrix[a, b]
    keep = (a != b) & np.isfinite(values)
    return float(np.mean(values[keep])) if keep.any() else None


def consecutive_mean(matrix: np.ndarray, trials: Sequence[int]) -> float | None:
    """Mean of ``matrix[k, k']`` over consecutive entries k, k' of ``trials`` that are different trials."""
    index = np.asarray(trials, dtype=int)
    return _mean_over(matrix, index[:-1], index[1:])


def pair_mean(matrix: np.ndarray, trials: Sequence[int]) -> float | None:
    """Mean of ``matrix[k, k']`` over the pairs of entries of ``trials`` that are different trials."""
    index = np.asarray(trials, dtype=int)
    a, b = np.triu_indices(len(index), 1)
    return _mean_over(matrix, index[a], index[b])


def posture_deviation(paths: Sequence[np.ndarray]) -> float | None:
    r"""Cumulative posture deviation [%]: mean over consecutive trials of
    :math:`D_k = 100\,\mathrm{mean}_s\|w_{k+1}(s) - w_k(s)\| / L_k`."""
    return consecutive_mean(deviation_matrix(paths), list(range(len(paths))))


def repeatability(paths: Sequence[np.ndarray]) -> float | None:
    """Task repeatability C in [0, 1]: mean over trial pairs of the posture consistency :math:`C_{ij}`."""
    return pair_mean(consistency_matrix(paths), list(range(len(paths))))


def trial_metrics(
    log: Log, events: Mapping[str, float], transitions: Sequence[Mapping], kinds: Kinds | None = None
) -> dict:
    approach = approach_adaptation(log, events)
    lat = latency(log, events, transitions, kinds)
    return {
        "approach_dr_m": None if approach is None else approach.dr_m,
        "approach_dtheta_rad": None if approach is None else approach.dtheta_rad,
        "latency_s": lat.lag_s,
        "latency_cues_s": lat.lags,
        "motion_s": lat.motion_s,
        "motion_cues_s": lat.motions,
        "grasp_correction_mm": grasp_correction(log, events),
    }


def _mean(values):
    return float(np.mean(values)) if values else None


def _interval(values, statistic, key):
    interval = bootstrap_interval(values, statistic, seed=key)
    return None if interval is None else list(interval)


def summarize(trials: Sequence[dict], paths: Sequence[np.ndarray]) -> dict:
    """Table I values over the trials of one task and condition: the means over the successful trials (``paths``:
    their wrist paths, in trial order), each value with the number of trials it rests on (``<key>_n``) and its
    95 % interval (``<key>_ci95``: Wilson for the success rate, a seeded bootstrap over trials otherwise); the
    failed trials listed in ``failures``."""
    ok = [t for t in trials if t["success"]]
    out = {
        "trials": len(trials),
        "failures": [{"index": t["index"], "failure": t["failure"]} for t in trials if not t["success"]],
    }
    out["success_rate"] = len(ok) / len(trials) if trials else 0.0
    out["success_rate_n"] = len(trials)
    wilson = wilson_interval(len(ok), len(trials))
    out["success_rate_ci95"] = None if wilson is None else list(wilson)
    for key, row_key, statistic in (
        ("approach_dr_mean_m", "approach_dr_m", None),
        ("approach_dr_std_m", "approach_dr_m", np.std),
        ("approach_dtheta_mean_rad", "approach_dtheta_rad", None),
        ("approach_dtheta_std_rad", "approach_dtheta_rad", np.std),
        ("latency_s", "latency_s", None),
        ("motion_s", "motion_s", None),
        ("grasp_correction_mm", "grasp_correction_mm", None),
    ):
        values = [t[row_key] for t in ok if t.get(row_key) is not None]
        out[key] = float((statistic or np.mean)(values)) if values else None
        out[key + "_n"] = len(values)
        out[key + "_ci95"] = _interval(values, statistic, key)
    trial_ids = list(range(len(paths)))
    for key, matrix, set_mean in (
        ("posture_deviation_pct", deviation_matrix(paths), consecutive_mean),
        ("repeatability_C", consistency_matrix(paths), pair_mean),
    ):
        out[key] = set_mean(matrix, trial_ids)
        out[key + "_n"] = len(paths)
        out[key + "_ci95"] = (
            _interval(trial_ids, lambda ids, set_mean=set_mean, matrix=matrix: set_mean(matrix, list(ids)), key)
            if len(paths) >= MIN_SET_TRIALS
            else None
        )
    for key, names in (
        ("latency_cues_s", [name for name, _ in WINDOWS]),
        ("motion_cues_s", [name for name, kind in WINDOWS if kind is not None]),
    ):
        out[key] = {name: _mean([t[key][name] for t in ok if t.get(key, {}).get(name) is not None]) for name in names}
    return out
