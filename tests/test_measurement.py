"""The measurement chain of ``metrics.source: tracker``: the follower's wrist through the tracking camera."""

import json

import numpy as np
import pytest

from isot_cli.metrics.measurement import (
    MeasurementChain,
    TrackingChain,
    camera_entry,
    chain_from_manifest,
    tracked_wrist,
    with_source,
)
from isot_cli.metrics.run import run_metrics
from isot_cli.metrics.table1 import WRIST_VALUES
from isot_cli.perception.camera import CameraPose, Intrinsics
from tests.test_metrics import synthetic_trial

#: A camera 2 m in front of the workspace looking along +x (optical z = world x, optical y = -world z).
POSE = CameraPose(np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]), np.array([-1.5, 0.0, 0.5]))
K = Intrinsics(200.0, 200.0, 160.0, 120.0, 320, 240)


def chain(pixel_noise=0.0, depth_noise=0.0, rate=5.0, delay=0.1, cutoff=2.0) -> TrackingChain:
    return TrackingChain(POSE, K, rate, delay, pixel_noise, depth_noise, cutoff)


def test_without_noise_a_still_wrist_reads_true():
    t = np.arange(500) * 0.01
    wrist = np.tile([0.4, 0.1, 0.6], (len(t), 1))
    out = tracked_wrist(t, wrist, chain(), np.random.default_rng(0))
    np.testing.assert_allclose(out, wrist, atol=1e-12)


def test_a_step_reads_late_by_the_delay_and_settles_through_the_low_pass():
    t = np.arange(1000) * 0.01
    wrist = np.where((t >= 4.0)[:, None], [0.5, 0.0, 0.5], [0.4, 0.0, 0.5])
    out = tracked_wrist(t, wrist, chain(delay=0.1), np.random.default_rng(0))
    # the frame captured at 4.0 s is the first to see the step; it is time-stamped 4.1 s, and the interpolation
    # from the previous frame's stamp (3.9 s) starts the rise there
    assert out[t <= 3.9 + 1e-9, 0].max() == pytest.approx(0.4)
    alpha = 1.0 - np.exp(-2.0 * np.pi * 2.0 * 0.2)
    assert out[np.searchsorted(t, 4.1 - 1e-9), 0] == pytest.approx(0.4 + 0.1 * alpha)
    assert out[-1, 0] == pytest.approx(0.5, abs=1e-6)


def test_the_noise_is_the_cameras_depth_and_pixel_noise_seeded_per_trial():
    t = np.arange(20000) * 0.01
    wrist = np.tile([0.5, 0.0, 0.5], (len(t), 1))  # 2 m along the optical axis
    out = tracked_wrist(t, wrist, chain(depth_noise=0.004, cutoff=1e3), np.random.default_rng(3))
    frames = out[10::20]  # one sample per frame, at its time stamp (capture + delay)
    assert np.std(frames[:, 0]) == pytest.approx(0.004, rel=0.1)  # depth: world x here
    assert np.std(frames[:, 1]) < 1e-12 and np.std(frames[:, 2]) < 1e-12
    lateral = tracked_wrist(t, wrist, chain(pixel_noise=0.5, cutoff=1e3), np.random.default_rng(3))[10::20]
    assert np.std(lateral[:, 1]) == pytest.approx(0.5 * 2.0 / 200.0, rel=0.1)  # z / f per pixel
    again = tracked_wrist(t, wrist, chain(depth_noise=0.004, cutoff=1e3), np.random.default_rng(3))
    np.testing.assert_array_equal(out, again)


def test_run_metrics_reports_both_sources_and_table_i_from_the_declared_one():
    trials = [synthetic_trial(k, shift=(0.01 * k, 0.0, 0.0)) for k in range(4)]
    truth = run_metrics(trials, pipeline=False)["summary"]
    noisy = chain(pixel_noise=0.5, depth_noise=0.004)
    for source in ("truth", "tracker"):
        summary = run_metrics(trials, False, None, MeasurementChain(source, noisy, 7))["summary"]
        assert summary["metrics_source"] == source
        by = summary["wrist_by_source"]
        assert all(by[source][key] == summary[key] for key in WRIST_VALUES)
        assert all(by["truth"][key] == truth[key] for key in WRIST_VALUES)
        assert summary["grasp_correction_mm"] == truth["grasp_correction_mm"]  # not read from the wrist
    moved = by["tracker"]
    assert moved["posture_deviation_pct"] > truth["posture_deviation_pct"]
    assert moved["repeatability_C"] < truth["repeatability_C"]
    assert moved["approach_dr_mean_m"] != truth["approach_dr_mean_m"]


def test_each_trial_has_its_own_noise_stream_from_the_run_seed():
    meta, log = synthetic_trial()
    noisy = MeasurementChain("tracker", chain(pixel_noise=0.5, depth_noise=0.004), 7)
    a, b = with_source(log, noisy, 0)["wrist"], with_source(log, noisy, 1)["wrist"]
    assert not np.array_equal(a, b)
    np.testing.assert_array_equal(a, with_source(log, noisy, 0)["wrist"])
    np.testing.assert_array_equal(log["wrist"], synthetic_trial()[1]["wrist"])  # the log is not changed


def test_the_manifest_records_the_scenes_tracking_camera():
    from isot_cli.models.scene import load_scene

    model = load_scene("bolt_nut").model
    entry = json.loads(json.dumps(camera_entry(model)))
    rotation = np.array(entry["rotation"])
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(entry["translation"], [-0.35, -0.15, 0.75])  # scenes/workcell.xml
    manifest = {
        "seed": 3,
        "tracking_camera": entry,
        "config": {
            "perception": {"tracking": dict.fromkeys(("rate", "delay", "pixel_noise", "depth_noise", "cutoff"), 1.0)},
            "metrics": {"source": "tracker"},
        },
    }
    loaded = chain_from_manifest(manifest)
    assert loaded is not None and loaded.source == "tracker" and loaded.seed == 3
    assert loaded.tracking.intrinsics.width == model.cam_resolution[model.cam("tracking_camera").id][0]
    assert chain_from_manifest({"seed": 3, "config": {}}) is None  # recorded before the chain
