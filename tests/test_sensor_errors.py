"""The sensors' error models of ``realism: lab`` (perception/sensor_errors): each against its model's parameters."""

import math

import numpy as np
import pytest

from isot_cli import constants as C
from isot_cli.config.sensing import CalibrationErrors, KeypointErrors, StereoDepth, StructuredLightDepth, TaxelErrors
from isot_cli.perception.camera import CameraPose, Intrinsics
from isot_cli.perception.sensor_errors.calibration import NO_OFFSET, PoseOffset, draw_offset
from isot_cli.perception.sensor_errors.depth import DepthErrorModel
from isot_cli.perception.sensor_errors.keypoints import (
    BANDS,
    COCO_SIGMA,
    FLIP,
    GOOD,
    INVERSION,
    JITTER,
    MISS,
    KeypointErrorModel,
    classify,
    distance,
)
from isot_cli.perception.sensor_errors.taxels import TaxelErrorModel, neighbour_matrix

K = Intrinsics(200.0, 200.0, 80.0, 60.0, 160, 120)


# -- depth ------------------------------------------------------------------------------------------------------------
def test_the_structured_light_axial_noise_is_nguyens():
    model = DepthErrorModel(StructuredLightDepth(), K)
    assert model.sigma_z(0.5) == pytest.approx(0.00122, rel=0.01)  # 1.2 + 1.9 (0.1)^2 mm
    assert model.sigma_z(1.0) == pytest.approx(0.00188, rel=0.01)
    assert model.sigma_z(1.0, math.radians(50)) == model.sigma_z(1.0)  # the grazing term starts at 60 deg
    assert model.sigma_z(1.0, math.radians(75)) > model.sigma_z(1.0) + 0.0001


def test_the_stereo_rms_error_grows_with_the_square_of_the_range():
    spec = StereoDepth()
    model = DepthErrorModel(spec, K)
    assert model.sigma_z(1.0) == pytest.approx(spec.subpixel / (spec.focal_px * spec.baseline))
    assert model.sigma_z(2.0) == pytest.approx(4 * model.sigma_z(1.0))


def test_quantisation_steps_are_the_sensors():
    light = DepthErrorModel(StructuredLightDepth(), K)
    z = np.linspace(0.9, 1.1, 2001)
    levels = np.unique(light.quantize(z))
    step = 1.0**2 * 0.125 / (580.0 * 0.075)  # z^2 q / (f B) at 1 m
    assert np.median(np.diff(levels)) == pytest.approx(step, rel=0.05)
    stereo = DepthErrorModel(StereoDepth(), K)
    assert np.allclose(stereo.quantize(np.array([0.5004, 0.5006])), [0.500, 0.501])


def test_a_near_object_casts_a_shadow_on_its_left_and_invalid_edges():
    """A box 0.5 m away in front of a wall 1.0 m away: the second view sits to the camera's right, so the wall
    just left of the box is hidden from it (a hole as wide as the disparity difference), and the box's outline
    is invalid; scale 0 reads the exact image."""
    depth = np.full((120, 160), 1.0, dtype=np.float32)
    depth[:, 80:120] = 0.5
    spec = StructuredLightDepth(lateral_px=0.0)
    model = DepthErrorModel(spec, K)
    read = model.image(depth, np.random.default_rng(0))
    shadow = K.fx * spec.baseline * (1 / 0.5 - 1 / 1.0)  # [px]
    row = read[60]
    assert np.all(row[82:118] > 0) and np.all(row[:60] > 0)  # the box and the far wall
    holes = np.flatnonzero(row[:82] == 0)
    assert holes.min() == pytest.approx(80 - shadow, abs=1.5) and holes.max() >= 79
    assert row[120] == 0  # the right edge pixel
    off = DepthErrorModel(spec.model_copy(update={"scale": 0.0}), K)
    np.testing.assert_array_equal(off.image(depth, np.random.default_rng(0)), depth)


# -- keypoints --------------------------------------------------------------------------------------------------------
def test_the_classes_come_at_their_rates_and_persist():
    spec = KeypointErrors()
    model = KeypointErrorModel(spec, np.random.default_rng(3))
    truth = np.random.default_rng(1).uniform(0, 300, (len(C.COCO18_KEYPOINTS), 2))
    frames = [model.read(truth) for _ in range(6000)]
    classes = np.array([f.classes for f in frames])
    paired = FLIP != np.arange(len(FLIP))
    assert np.mean(classes[:, paired] == JITTER) == pytest.approx(spec.jitter, abs=0.01)
    assert np.mean(classes[:, paired] == MISS) == pytest.approx(spec.miss, abs=0.01)
    assert np.mean(classes[:, paired] == INVERSION) == pytest.approx(spec.inversion, abs=0.01)
    assert not np.any(classes[:, ~paired] == INVERSION)  # the nose and neck have no counterpart
    pixels = np.array([f.pixels for f in frames])
    unchanged = np.all(pixels[1:] == pixels[:-1], axis=-1)
    assert np.mean(unchanged) == pytest.approx(spec.persistence, abs=0.02)


def test_readings_classify_as_their_drawn_class():
    """Ronchi and Perona's classification of the readings returns the drawn classes, but where a miss lands near
    the keypoint's counterpart (then an inversion by their rule)."""
    model = KeypointErrorModel(KeypointErrors(jitter=0.3, miss=0.2, inversion=0.2), np.random.default_rng(5))
    truth = np.column_stack([np.arange(18) * 40.0, (np.arange(18) % 2) * 300.0])
    readings = [model.read(truth) for _ in range(300)]
    drawn = np.array([r.classes for r in readings])
    measured = classify(np.array([r.pixels for r in readings]), np.broadcast_to(truth, (300, 18, 2)), readings[0].scale)
    assert np.mean(measured == drawn) > 0.97
    assert np.all(measured[drawn == GOOD] == GOOD) and np.all(measured[drawn == JITTER] == JITTER)


def test_keypoint_similarity_bands():
    assert distance(np.array(BANDS[GOOD][0])) == pytest.approx(math.sqrt(-2 * math.log(0.85)))
    s = 100.0
    truth = np.zeros((1, 18, 2))
    at = np.zeros((1, 18, 2))
    at[0, :, 0] = s * 2 * COCO_SIGMA * distance(np.array(0.7))  # ks 0.7: jitter
    assert np.all(classify(at, truth, s) == JITTER)


# -- taxels -----------------------------------------------------------------------------------------------------------
POSITIONS = np.array([[y, z] for y in (0.0, 0.002) for z in (0.0, 0.002)])  # a 2 x 2 grid [m]


def test_the_nominal_curve_decodes_the_divider_and_the_tare_zeroes_the_rest():
    spec = TaxelErrors(scale=0.0)
    rest = np.full((1, 4), 0.002)
    model = TaxelErrorModel(spec, POSITIONS, rest, np.random.default_rng(0))
    d = np.linspace(0.0005, 0.004, 8)
    assert np.allclose(model.decode(model.voltage(d)), d)
    np.testing.assert_allclose(model.read(rest, 0.0), rest, atol=1e-12)
    np.testing.assert_allclose(model.read(rest - 0.0001, 0.001), rest - 0.0001, atol=1e-12)
    zeros = np.zeros((1, 4))
    assert model.read(zeros, 0.002) is zeros  # a delayed sensor's empty history passes through


def test_crosstalk_mixes_grid_neighbours_and_keeps_a_uniform_signal():
    neighbours = neighbour_matrix(POSITIONS)
    assert neighbours.sum(axis=1).tolist() == [2, 2, 2, 2]  # no diagonal neighbours
    model = TaxelErrorModel(TaxelErrors(), POSITIONS, np.full((1, 4), 0.002), np.random.default_rng(0))
    np.testing.assert_allclose(model.mixing.sum(axis=0), 1.0)
    uniform = np.full((1, 4), 0.3)
    np.testing.assert_allclose(uniform @ model.mixing, uniform)


def test_hysteresis_separates_loading_and_unloading_by_its_width():
    spec = TaxelErrors(noise_lsb=0.0, drift_lsb=0.0, adc_bits=16, crosstalk=0.0, hysteresis=0.00001)
    rest = np.full((1, 1), 0.002)
    model = TaxelErrorModel(spec, np.zeros((1, 2)), rest, np.random.default_rng(0))
    ramp = 0.002 - np.linspace(0.0, 0.0002, 50)
    up = [model.read(np.full((1, 1), d), k * 0.001)[0, 0] for k, d in enumerate(ramp)]
    down = [model.read(np.full((1, 1), d), 0.05 + k * 0.001)[0, 0] for k, d in enumerate(ramp[::-1])]
    assert np.max(np.abs(np.array(up) - np.array(down[::-1]))) == pytest.approx(spec.hysteresis, rel=0.02)


def test_drift_grows_as_a_random_walk():
    spec = TaxelErrors(noise_lsb=0.0, adc_bits=16, hysteresis=0.0, crosstalk=0.0, drift_lsb=1.0)
    rest = np.full((400, 1), 0.002)
    model = TaxelErrorModel(spec, np.zeros((1, 2)), rest, np.random.default_rng(0))
    model.read(rest, 0.0)
    after = model.read(rest, 100.0)
    assert np.std(model.drift) == pytest.approx(10.0, rel=0.1)  # 1 LSB / sqrt(s) over 100 s
    assert np.std(after - rest) > 0


# -- calibration ------------------------------------------------------------------------------------------------------
def test_calibration_errors_have_their_rms_and_compose_in_the_camera_frame():
    spec = CalibrationErrors().hand_eye
    rng = np.random.default_rng(0)
    draws = [draw_offset(spec, 1.0, rng) for _ in range(4000)]
    assert math.sqrt(np.mean([np.sum(d.translation**2) for d in draws])) == pytest.approx(spec.translation, rel=0.05)
    angle = math.degrees(math.sqrt(np.mean([np.sum(d.rotation_vector**2) for d in draws])))
    assert angle == pytest.approx(spec.rotation, rel=0.05)
    pose = CameraPose(np.eye(3)[[1, 0, 2]] * [1, 1, -1], np.array([0.3, 0.1, 0.5]))
    assert NO_OFFSET.apply(pose).rotation == pytest.approx(pose.rotation)
    shift = PoseOffset(np.array([0.0, 0.0, 0.01]), np.zeros(3))  # 1 cm along the optical axis
    np.testing.assert_allclose(shift.apply(pose).translation, pose.translation + 0.01 * pose.rotation[:, 2])
