"""Confidence intervals against reference values (hand-computed and scipy.stats), and the findings rules."""

import numpy as np
import pytest
import scipy.stats as st

from isot_cli.metrics import statistics as S
from isot_cli.metrics.findings import CLAIMS, verdict


def test_wilson_hand_computed():
    assert S.wilson_interval(8, 10) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert S.wilson_interval(2, 3) == pytest.approx((0.2077, 0.9385), abs=1e-4)
    assert S.wilson_interval(5, 5) == pytest.approx((0.5655, 1.0), abs=1e-4)
    assert S.wilson_interval(0, 5) == pytest.approx((0.0, 0.4345), abs=1e-4)
    assert S.wilson_interval(0, 0) is None


@pytest.mark.parametrize("k, n", [(8, 10), (1, 5), (3, 5), (0, 5), (10, 10), (37, 40)])
def test_wilson_matches_scipy(k, n):
    reference = st.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    ours = S.wilson_interval(k, n, z=st.norm.ppf(0.975))
    assert ours == pytest.approx((reference.low, reference.high), abs=1e-12)


def test_bootstrap_of_the_mean_and_std_matches_scipy():
    x = np.array([2.1, 3.4, 1.9, 5.0, 2.8, 3.3])
    for statistic in (None, np.std):
        reference = st.bootstrap(
            (x,), statistic or np.mean, n_resamples=S.RESAMPLES, method="percentile", rng=np.random.default_rng(7)
        ).confidence_interval
        assert S.bootstrap_interval(x, statistic, seed=7) == pytest.approx((reference.low, reference.high), rel=1e-12)


def test_bootstrap_is_deterministic_per_key_and_needs_two_values():
    x = [0.4, 0.5, 0.55, 0.7]
    assert S.bootstrap_interval(x, seed="latency_s") == S.bootstrap_interval(x, seed="latency_s")
    assert S.bootstrap_interval(x, seed="latency_s") == S.bootstrap_interval(x, seed=S.seed_of("latency_s"))
    assert S.seed_of("latency_s") == 2694778857  # CRC-32: the same in every process
    assert S.bootstrap_interval([0.5], seed=0) is None
    assert S.bootstrap_interval([0.5, 0.5, 0.5], seed=0) == (0.5, 0.5)


def test_bootstrap_of_a_set_statistic_skips_undefined_resamples():
    # a statistic defined only on resamples with two different trials: [0, 0] and [1, 1] are left out
    matrix = np.array([[np.nan, 0.3], [0.3, np.nan]])

    def pair(ids):
        values = [matrix[a, b] for a, b in zip(ids[:-1], ids[1:]) if a != b]
        return float(np.mean(values)) if values else None

    assert S.bootstrap_interval([0, 1], pair, seed=1) == (0.3, 0.3)
    assert S.bootstrap_interval([0, 1], lambda ids: None, seed=1) is None


def test_ordered_and_similar_verdicts():
    assert S.ordered_verdict((1.0, 2.0), (3.0, 4.0), "below") == "yes"
    assert S.ordered_verdict((3.0, 4.0), (1.0, 2.0), "below") == "no"
    assert S.ordered_verdict((1.0, 3.5), (3.0, 4.0), "below") == "inconclusive"
    assert S.ordered_verdict((3.0, 4.0), (1.0, 2.0), "above") == "yes"
    assert S.ordered_verdict(None, (1.0, 2.0), "above") == "inconclusive"
    assert S.similar_verdict((0.60, 0.62), (0.61, 0.63), 0.1) == "yes"
    assert S.similar_verdict((0.60, 0.62), (0.70, 0.72), 0.1) == "no"
    assert S.similar_verdict((0.2, 1.0), (0.5, 0.6), 0.1) == "inconclusive"  # overlap, but too wide to tell


def test_findings_per_claim():
    hrc = {
        "grasp_correction_mm_ci95": [1.0, 3.0],
        "posture_deviation_pct_ci95": [0.1, 0.2],
        "repeatability_C_ci95": [0.5, 0.9],
        "latency_s_ci95": [20.0, 30.0],
        "approach_dr_mean_m_ci95": [0.60, 0.62],
        "approach_dtheta_mean_rad_ci95": [0.60, 0.62],
    }
    hhc = {
        "grasp_correction_mm_ci95": [10.0, 30.0],
        "posture_deviation_pct_ci95": [0.15, 5.0],
        "repeatability_C_ci95": [0.95, 0.99],
        "latency_s_ci95": None,
        "approach_dr_mean_m_ci95": [0.61, 0.63],
        "approach_dtheta_mean_rad_ci95": [1.0, 1.2],
    }
    assert [verdict(claim, hrc, hhc) for claim in CLAIMS] == ["yes", "inconclusive", "no", "inconclusive", "no"]
    hhc["approach_dtheta_mean_rad_ci95"] = [0.61, 0.63]
    assert verdict(CLAIMS[-1], hrc, hhc) == "yes"
