"""Table I metrics on synthetic trial logs with hand-computed values."""

import math

import numpy as np
import pytest

from isot_cli.metrics import table1 as M
from isot_cli.metrics.run import FRAMES, LEGACY_FRAME, run_metrics

STATES = ("home", "pregrasp", "grasp", "manipulate", "release")
HOME, PREGRASP, GRASP, LIFT = (
    np.array(p) for p in ([0.3, 0.0, 0.6], [0.5, 0.4, 0.5], [0.5, 0.4, 0.2], [0.5, 0.4, 0.3])
)
#: The follower's movements (start, end [s], goal): reach, grasp approach, lift, return home.
MOVES = ((1.3, 2.3, PREGRASP), (2.6, 3.4, GRASP), (3.8, 4.6, LIFT), (7.4, 8.4, HOME))


def minimum_jerk_path(t, moves, start):
    wrist, here = np.tile(start, (len(t), 1)), start
    for t0, t1, goal in moves:
        tau = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        after = t >= t0
        wrist[after] = here + np.outer(s[after], goal - here)
        here = goal
    return wrist


def synthetic_trial(index=0, success=True, shift=(0.0, 0.0, 0.0), origin=None, palm=6.0, localized=1.8):
    """(trial json, log) of a complete trial: the leader holds up at 1.0 s, shows the palm at ``palm`` and is home at
    7.0 s; the follower reaches 1.3-2.3 s, descends 2.6-3.4 s, touches at 3.5 s, lifts 3.8-4.6 s, releases at 6.25 s
    and returns 7.4-8.4 s."""
    t = np.arange(900) * 0.01
    n = len(t)
    transitions = [
        {"time": 1.2, "from": "home", "to": "pregrasp", "cause": "hold up"},
        {"time": 2.5, "from": "pregrasp", "to": "grasp", "cause": "localized"},
        {"time": 3.6, "from": "grasp", "to": "manipulate", "cause": "cone"},
        {"time": 6.2, "from": "manipulate", "to": "release", "cause": "palm"},
        {"time": 7.3, "from": "release", "to": "home", "cause": "leader home"},
    ]
    state = np.zeros(n)
    for tr in transitions:
        state[t >= tr["time"] - 1e-9] = STATES.index(tr["to"])
    wrist = minimum_jerk_path(t, MOVES, HOME) + np.asarray(shift)
    touching = (t >= 3.5 - 1e-9) & (t < 6.25 - 1e-9)
    centroid = np.full((n, 3), np.nan)
    centroid[touching] = 0.0
    centroid[touching & (t >= 5.0)] = [0.002, 0.0, 0.0]  # one 2 mm slip in the object's frame
    gestures = np.column_stack([(t >= 1.0) & (t < palm), (t >= palm) & (t < 7.0), (t < 0.8) | (t >= 7.0)])
    log = {
        "t": t,
        "state": state,
        "q": np.zeros((n, 7)),
        "wrist": wrist,
        "tcp": wrist,
        "follower_origin": np.tile(np.zeros(3) if origin is None else origin, (n, 1)),
        "leader_gestures": gestures.astype(float),
        "signal_grasp_established": touching.astype(float),
        "contact_centroid": centroid,
        "pad_normal": np.zeros((n, 2)),
        "pad_tangential": np.zeros((n, 2, 3)),
        "manipulability": np.full(n, np.nan),
        "joint_deviation": np.full(n, np.nan),
    }
    events = {
        "leader_holds_up": 1.0,
        "left_home": 1.2,
        "object_localized": localized,
        "at_pregrasp": 2.4,
        "grasp_established": 3.6,
        "lift_done": 4.7,
        "leader_open_palm": palm,
        "manipulation_end": 6.2,
        "released": 6.25,
        "leader_at_home": 7.0,
        "follower_home": 8.5,
    }
    meta = {
        "index": index,
        "success": success,
        "failure": None if success else "timeout after 40 s in state 'manipulate' (leader: follow)",
        "events": events,
        "transitions": transitions,
    }
    return meta, log


def wrist_path_of(trial):
    meta, log = trial
    return M.wrist_path(log, meta["events"])


def test_approach_adaptation_hand_computed():
    meta, log = synthetic_trial()
    approach = M.approach_adaptation(log, meta["events"])
    assert approach.dr_m == pytest.approx(np.linalg.norm(PREGRASP - HOME))
    cos = HOME @ PREGRASP / (np.linalg.norm(HOME) * np.linalg.norm(PREGRASP))
    assert approach.dtheta_rad == pytest.approx(math.acos(cos))
    assert M.approach_adaptation(log, {"left_home": 1.2}) is None


def test_dtheta_is_taken_in_the_followers_own_frame():
    shoulder = np.array([0.3, 0.0, 0.9])  # a human follower's shoulder straight above its hanging wrist
    meta, robot = synthetic_trial()
    _, human = synthetic_trial(origin=shoulder)
    base = M.approach_adaptation(robot, meta["events"])
    own = M.approach_adaptation(human, meta["events"])
    assert own.dr_m == pytest.approx(base.dr_m)  # a fixed origin leaves the distance as it is
    q_h, q_p = HOME - shoulder, PREGRASP - shoulder  # (0, 0, -0.3) and (0.2, 0.4, -0.4)
    assert own.dtheta_rad == pytest.approx(math.acos(q_h @ q_p / (np.linalg.norm(q_h) * np.linalg.norm(q_p))))
    assert abs(own.dtheta_rad - base.dtheta_rad) > 0.2
    del human["follower_origin"]  # an old log: the world origin
    assert M.approach_adaptation(human, meta["events"]).dtheta_rad == pytest.approx(base.dtheta_rad)


def test_latency_windows_are_disjoint_and_separate_lag_from_motion():
    meta, log = synthetic_trial()
    lat = M.latency(log, meta["events"], meta["transitions"])
    # movement onsets: 5 mm/s is reached 20 ms into each minimum-jerk movement
    expected_lags = {
        "hold_up -> reach": 1.32 - 1.0,
        "localized -> grasp": 2.62 - 2.4,  # localized at 1.8 s, during the reach: counts from arrival
        "contact -> lift": 3.82 - 3.5,
        "open_palm -> release": 6.25 - 6.0,
        "leader_home -> return": 7.42 - 7.0,
    }
    expected_motions = {
        "hold_up -> reach": 2.4 - 1.32,
        "localized -> grasp": 3.5 - 2.62,
        "contact -> lift": 4.7 - 3.82,
        "leader_home -> return": 8.5 - 7.42,
    }
    assert lat.lags == pytest.approx(expected_lags, abs=0.015)
    assert lat.motions == pytest.approx(expected_motions, abs=0.015)
    assert lat.lag_s == pytest.approx(sum(lat.lags.values()))
    assert lat.motion_s == pytest.approx(sum(lat.motions.values()))
    # no interval twice: the windows add up to [cue, completion] of each, gaps between windows left out
    assert lat.lag_s + lat.motion_s == pytest.approx(
        (2.4 - 1.0) + (3.5 - 2.4) + (4.7 - 3.5) + (6.25 - 6.0) + (8.5 - 7.0)
    )


def test_a_cue_before_the_previous_completion_counts_from_it():
    meta, log = synthetic_trial(palm=4.5)  # the palm shows while the follower still lifts (done at 4.7 s)
    lat = M.latency(log, meta["events"], meta["transitions"])
    assert lat.lags["open_palm -> release"] == pytest.approx(6.25 - 4.7)
    assert lat.motions["contact -> lift"] == pytest.approx(4.7 - 3.82, abs=0.015)


def test_latency_of_an_incomplete_trial_and_of_an_old_log():
    meta, log = synthetic_trial()
    del meta["events"]["follower_home"]
    lat = M.latency(log, meta["events"], meta["transitions"])
    assert lat.lag_s is None and lat.motion_s is None and lat.lags["leader_home -> return"] is None
    assert lat.lags["open_palm -> release"] == pytest.approx(0.25)
    meta, log = synthetic_trial()
    gestures = log.pop("leader_gestures")  # without the instrument's gestures: the perceived signals
    for k, name in enumerate(M.GESTURES):
        log["signal_leader_" + name] = np.roll(gestures[:, k], 10)  # perceived 0.1 s late
    assert M.latency(log, meta["events"], meta["transitions"]).lags["hold_up -> reach"] == pytest.approx(
        1.32 - 1.1, abs=0.015
    )


def test_grasp_correction_is_the_centroid_path_in_millimetres():
    meta, log = synthetic_trial()
    log["contact_centroid"][520] = np.nan  # a sample without contact is skipped
    assert M.grasp_correction(log, meta["events"]) == pytest.approx(2.0)


def test_posture_deviation_hand_computed():
    a = wrist_path_of(synthetic_trial())
    b = a + np.array([0.0, 0.01, 0.0])  # the next trial 1 cm to the side all along
    assert M.posture_deviation([a, b]) == pytest.approx(100 * 0.01 / M.path_length(a))
    assert M.posture_deviation([a]) is None


def test_shifting_a_path_lowers_repeatability():
    a = wrist_path_of(synthetic_trial())
    length = M.path_length(a)
    assert M.repeatability([a, a.copy()]) == pytest.approx(1.0)
    shifted = a + np.array([0.1, 0.0, 0.0])  # the same path, 10 cm away
    assert M.repeatability([a, shifted]) == pytest.approx(math.exp(-0.1 / (M.REPEATABILITY_SCALE * length)))
    assert M.repeatability([a, shifted]) < 0.35
    assert M.repeatability([a, a + [0.01, 0, 0]]) > M.repeatability([a, shifted])
    # three trials: the mean over the three pairs
    c = a + np.array([0.0, 0.05, 0.0])
    pairs = [math.exp(-d / (M.REPEATABILITY_SCALE * length)) for d in (0.1, 0.05, math.hypot(0.1, 0.05))]
    assert M.repeatability([a, shifted, c]) == pytest.approx(np.mean(pairs))


def test_a_failed_trial_counts_in_n_and_failures_but_not_in_the_means():
    good = [synthetic_trial(0), synthetic_trial(1, shift=(0.02, 0.0, 0.0))]
    failed = synthetic_trial(2, success=False, shift=(0.3, 0.0, 0.0))  # its log is complete but it failed
    metrics = run_metrics(good + [failed], "hrc", pipeline=False)
    s = metrics["summary"]
    assert s["trials"] == s["success_rate_n"] == 3 and s["success_rate"] == pytest.approx(2 / 3)
    assert s["failures"] == [{"index": 2, "failure": failed[0]["failure"]}]
    assert s["latency_s_n"] == s["approach_dr_mean_m_n"] == s["repeatability_C_n"] == 2
    assert s["latency_s"] == pytest.approx(metrics["trials"][0]["latency_s"])
    assert metrics["trials"][2]["latency_s"] is not None  # computed for the failed trial, kept out of the mean
    alone = run_metrics(good, "hrc", pipeline=False)["summary"]
    assert s["repeatability_C"] == pytest.approx(alone["repeatability_C"])
    assert s["posture_deviation_pct"] == pytest.approx(alone["posture_deviation_pct"])
    assert s["approach_frame"] == FRAMES["HRC"]
    assert s["success_rate_ci95"] == pytest.approx([0.2077, 0.9385], abs=1e-4)  # Wilson, 2 of 3
    assert s["repeatability_C_ci95"] is None  # a set-level interval needs 3 trials
    assert s["latency_s_ci95"][0] <= s["latency_s"] <= s["latency_s_ci95"][1]


def test_run_metrics_sorts_by_index_and_names_the_frame():
    trials = [synthetic_trial(k, shift=(0.01 * k, 0.0, 0.0)) for k in (3, 0, 1, 2)]
    metrics = run_metrics(trials, "HHC", pipeline=False)
    assert [t["index"] for t in metrics["trials"]] == [0, 1, 2, 3]
    assert metrics["summary"]["approach_frame"] == FRAMES["HHC"]
    lo, hi = metrics["summary"]["repeatability_C_ci95"]
    assert 0.0 <= lo <= metrics["summary"]["repeatability_C"] <= hi <= 1.0
    del trials[0][1]["follower_origin"]
    assert run_metrics(trials, "HHC", pipeline=False)["summary"]["approach_frame"] == LEGACY_FRAME


def test_perception_errors_are_the_median_over_published_estimates():
    from isot_cli.metrics.perception import perception_metrics, summarize_perception

    truth = np.zeros((5, 3))
    tracked = np.array([[0.01, 0, 0], [0.02, 0, 0], [0.03, 0, 0], [np.nan] * 3, [0.04, 0, 0]])
    estimate = np.full((5, 3), np.nan)
    estimate[2] = [0.0, 0.0, 0.005]
    log = {"tracked_wrist": tracked, "leader_wrist": truth, "object_estimate": estimate, "grasp_site": truth}
    metrics = perception_metrics(log)
    assert metrics["wrist_tracking_error_mm"] == pytest.approx(25.0)
    assert metrics["object_localization_error_mm"] == pytest.approx(5.0)
    assert perception_metrics({"tracked_wrist": np.full((3, 3), np.nan), "leader_wrist": np.zeros((3, 3))}) == {
        "wrist_tracking_error_mm": None,
        "object_localization_error_mm": None,
    }
    assert summarize_perception([metrics, {"wrist_tracking_error_mm": None}])["wrist_tracking_error_mm"] == 25.0


def test_failure_taxonomy_counts_by_state_and_cause():
    from isot_cli.metrics.run import failure_class, failure_taxonomy

    rows = [
        {
            "success": False,
            "failure": "timeout after 40 s in state 'pregrasp' (leader: follow)",
            "failure_state": "pregrasp",
        },
        {
            "success": False,
            "failure": "timeout after 40 s in state 'pregrasp' (leader: wait)",
            "failure_state": "pregrasp",
        },
        {
            "success": False,
            "failure": "timeout after 40 s in state 'pregrasp' (leader: follow)",
            "failure_state": "pregrasp",
        },
        {"success": False, "failure": "limit: joint2 acceleration 1.004", "failure_state": "grasp"},
        {"success": False, "failure": "worker died", "failure_state": None},
        {"success": True, "failure": None, "failure_state": None},
    ]
    assert failure_taxonomy(rows) == [
        {"state": "pregrasp", "cause": "timeout (leader: follow)", "count": 2},
        {"state": "-", "cause": "worker died", "count": 1},
        {"state": "grasp", "cause": "limit: commanded acceleration over Franka's", "count": 1},
        {"state": "pregrasp", "cause": "timeout (leader: wait)", "count": 1},
    ]
    assert failure_class("gave up: 4 grasps of the localized object failed") == "gave up: the grasps failed"
    assert failure_class("something new") == "something new"


#: The bundled states renamed; a state of kind pregrasp is named "grasp", so a metric going by names would measure
#: the grasp window in it.
RENAMED = {"home": "rest", "pregrasp": "grasp", "grasp": "take", "manipulate": "hold", "release": "let_go"}


def renamed_trial(meta):
    """``meta`` of :func:`synthetic_trial` with its states named as in RENAMED."""
    transitions = [tr | {"from": RENAMED[tr["from"]], "to": RENAMED[tr["to"]]} for tr in meta["transitions"]]
    return meta | {"transitions": transitions}


def test_the_metrics_go_by_the_states_kinds_not_their_names(tmp_path):
    import json

    from isot_cli.trial.runner import recompute_metrics

    meta, log = synthetic_trial()
    kinds = {name: kind for kind, name in RENAMED.items()}
    expected = M.trial_metrics(log, meta["events"], meta["transitions"])
    assert M.trial_metrics(log, meta["events"], renamed_trial(meta)["transitions"], kinds) == expected
    assert M.state_visit(renamed_trial(meta)["transitions"], "grasp", 0.0, kinds) == (2.5, 3.6)
    assert M.state_visit(renamed_trial(meta)["transitions"], "grasp", 0.0) == (1.2, 2.5)  # by name: the pregrasp
    trials = [synthetic_trial(k, shift=(0.01 * k, 0.0, 0.0)) for k in range(3)]
    original = run_metrics(trials, "hrc", pipeline=False)
    assert run_metrics([(renamed_trial(m), lg) for m, lg in trials], "hrc", False, kinds) == original
    # isot metrics: the kinds from the task the manifest records
    states = {name: {"kind": kind, "stack": kind} for name, kind in kinds.items()}
    manifest = {"condition": "hrc", "perception": "ground_truth", "config": {"states": states}}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    for m, lg in trials:
        (tmp_path / f"trial_{m['index']:04d}.json").write_text(json.dumps(renamed_trial(m)))
        np.savez_compressed(tmp_path / f"trial_{m['index']:04d}.npz", **lg)
    assert recompute_metrics(tmp_path) == original
    assert M.state_kinds(manifest["config"]) == kinds and M.state_kinds(None) == {}
