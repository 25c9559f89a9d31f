"""``isot sensors``: the datasheet's figures match their models' parameters (Nguyen's and the D400's depth SD,
the PoseFix class rates, the declared calibration RMS, the declared hysteresis)."""

import json

import pytest
from typer.testing import CliRunner

from isot_cli import constants as C
from isot_cli.cli.app import app


@pytest.fixture(scope="module")
def sheet():
    result = CliRunner().invoke(app, ["sensors", str(C.TASKS_DIR / "bolt_nut.yaml"), "--seed", "5"])
    assert result.exit_code == 0, result.output
    return json.loads(result.output.strip().splitlines()[-1])


def test_depth_sd_on_the_plane_probes_is_the_models(sheet):
    assert sheet["depth_tracking_sigma_0.5m_mm"] == pytest.approx(1.22, rel=0.10)  # Nguyen et al. 2012
    assert sheet["depth_tracking_sigma_1m_mm"] == pytest.approx(1.88, rel=0.10)
    assert sheet["depth_detection_sigma_0.5m_mm"] == pytest.approx(0.25 * 0.08 / (430 * 0.05) * 1e3, rel=0.10)
    assert sheet["depth_detection_sigma_1m_mm"] == pytest.approx(0.08 / (430 * 0.05) * 1e3, rel=0.10)
    assert 0.0 < sheet["depth_detection_holes"] < 0.3 and 0.0 < sheet["depth_tracking_holes"] < 0.3


def test_keypoint_class_rates_are_posefix_within_two_points(sheet):
    for name, rate in (("good", 0.77), ("jitter", 0.15), ("miss", 0.05), ("inversion", 0.03 * 16 / 18)):
        assert sheet[f"keypoints_{name}"] == pytest.approx(rate, abs=0.02), name


def test_tactile_and_calibration_figures(sheet):
    assert 10.0 <= sheet["tactile_hysteresis_um"] <= 10.0 + 16.0  # the declared play plus up to one ADC step
    assert 1.0 < sheet["tactile_force_rmse_pct_fs"] < 5.0
    assert sheet["calibration_hand_eye_rms_mm"] == pytest.approx(1.1, rel=0.05)
    assert sheet["calibration_hand_eye_rms_deg"] == pytest.approx(0.66, rel=0.05)
    assert sheet["calibration_tracking_extrinsic_rms_mm"] == pytest.approx(3.0, rel=0.05)
