"""Table I metrics on synthetic trajectories with hand-computed values."""

import math

import numpy as np
import pytest

from isot_cli.metrics import table1 as M


def straight_log(start, end, t0=0.0, t1=1.0, n=101):
    t = np.linspace(t0, t1, n)
    wrist = np.outer(1 - (t - t0) / (t1 - t0), start) + np.outer((t - t0) / (t1 - t0), end)
    return {"t": t, "wrist": wrist, "contact_centroid": np.full((n, 3), np.nan)}


def test_approach_adaptation_hand_computed():
    log = straight_log(np.array([0.3, 0.0, 0.5]), np.array([0.0, 0.4, 0.5]))
    approach = M.approach_adaptation(log, {"left_home": 0.0, "at_pregrasp": 1.0})
    assert approach.dr_m == pytest.approx(0.5)
    assert approach.dtheta_rad == pytest.approx(math.pi / 2)
    assert M.approach_adaptation(log, {"left_home": 0.0}) is None


def test_dtheta_wraps_around():
    log = straight_log(np.array([-1.0, 0.1, 0.0]), np.array([-1.0, -0.1, 0.0]))
    approach = M.approach_adaptation(log, {"left_home": 0.0, "at_pregrasp": 1.0})
    assert approach.dtheta_rad == pytest.approx(2 * math.atan(0.1), abs=1e-9)


def test_latency_sums_the_cues():
    events = {"leader_holds_up": 1.0, "at_pregrasp": 3.0, "object_localized": 2.5, "grasp_established": 5.0,
              "lift_done": 6.5, "leader_open_palm": 10.0, "released": 10.25, "leader_at_home": 12.0,
              "follower_home": 14.0}
    total, cues = M.latency(events)
    assert total == pytest.approx(2.0 + 2.5 + 1.5 + 0.25 + 2.0)
    assert cues["open_palm -> released"] == pytest.approx(0.25)
    assert M.latency({"leader_holds_up": 1.0})[0] is None


def test_grasp_correction_is_the_centroid_path_in_millimetres():
    log = straight_log(np.zeros(3), np.ones(3), n=11)
    log["contact_centroid"] = np.zeros((11, 3))
    log["contact_centroid"][5:, 0] = 0.002  # one 2 mm slip in the object's frame
    log["contact_centroid"][8, :] = np.nan  # a sample without contact is skipped
    assert M.grasp_correction(log, {"grasp_established": 0.0, "released": 1.0}) == pytest.approx(2.0)


def test_posture_deviation_and_repeatability():
    a = M.wrist_path(straight_log(np.zeros(3), np.array([1.0, 0, 0])), {"left_home": 0.0, "manipulation_end": 1.0})
    b = a + np.array([0.0, 0.01, 0.0])  # the next trial 1 cm to the side all along
    assert M.path_length(a) == pytest.approx(1.0)
    assert M.posture_deviation([a, b]) == pytest.approx(1.0)  # 100 * 0.01 / 1.0 %
    # a minimum-jerk and a constant-speed profile: correlation hand-checked < 1; identical profiles: C = 1
    s = np.linspace(0, 1, M.RESAMPLE)
    jerk = np.column_stack([s ** 3 * (10 - 15 * s + 6 * s ** 2), 0 * s, 0 * s])
    assert M.repeatability([jerk, jerk + 0.1]) == pytest.approx(1.0)
    linear = np.column_stack([s, 0 * s, 0 * s])
    linear[:, 0] += 1e-3 * np.sin(40 * s)
    assert 0.0 <= M.repeatability([jerk, linear]) < 0.2


def test_summary_ignores_failed_trials():
    good = {"success": True, "approach_dr_m": 0.5, "approach_dtheta_rad": 0.1, "latency_s": 10.0,
            "latency_cues_s": {name: 2.0 for name, _, _ in M.CUES}, "grasp_correction_mm": 1.0}
    bad = {"success": False}
    summary = M.summarize([good, good | {"approach_dr_m": 0.7}, bad], [])
    assert summary["success_rate"] == pytest.approx(2 / 3)
    assert summary["approach_dr_mean_m"] == pytest.approx(0.6)
    assert summary["approach_dr_std_m"] == pytest.approx(0.1)
    assert summary["posture_deviation_pct"] is None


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
        "wrist_tracking_error_mm": None, "object_localization_error_mm": None}
    assert summarize_perception([metrics, {"wrist_tracking_error_mm": None}])["wrist_tracking_error_mm"] == 25.0
