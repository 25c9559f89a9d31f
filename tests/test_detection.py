"""The eye-in-hand detection pipeline: clustering, classification, determinism and task-object localization."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from isot_cli.models.scene import build_spec, load_scene
from isot_cli.perception import models
from isot_cli.perception.camera import DepthCamera
from isot_cli.perception.detection import (
    DetectionParams,
    DetectorError,
    ObjectDetector,
    classify,
    fit_classifier,
    load_classifier,
    locate,
)
from isot_cli.perception.detection_training import _look_at
from isot_cli.perception.object_library import BOX, CLASS_NAMES, add_object, object_class

OPEN = DetectionParams(crop_min=(-5.0, -5.0, -5.0), crop_max=(5.0, 5.0, 5.0))


def add_camera(spec: mujoco.MjSpec, position, target, name: str = "test_camera") -> None:
    """A camera with the detection camera's intrinsics at ``position`` looking at ``target``."""
    forward = np.asarray(target, float) - np.asarray(position, float)
    spec.worldbody.add_camera(
        name=name, pos=list(position), quat=list(_look_at(forward, 0.0)), fovy=58.0, resolution=[160, 120]
    )


def render(model: mujoco.MjModel, data: mujoco.MjData, camera: str):
    cam = DepthCamera(model, camera)
    try:
        return cam.render(data), cam.intrinsics, cam.pose(data)
    finally:
        cam.close()


@pytest.mark.parametrize(
    "task, body, parts",
    [("bolt_nut", "bolt", ("bolt_head", "bolt_shank", "nut")), ("marker_cap", "marker", ("marker_barrel", "cap"))],
)
def test_task_classes_have_the_scene_geometry(task, body, parts):
    model = load_scene(task).model
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cls = object_class({"bolt_nut": "nut_bolt", "marker_cap": "marker_cap"}[task])
    frame = data.body(body)
    for name, part in zip(parts, cls.parts):
        local = frame.xmat.reshape(3, 3).T @ (data.geom(name).xpos - frame.xpos)
        assert model.geom(name).type == part.type
        np.testing.assert_allclose(model.geom(name).size[:2], part.size[:2], atol=1e-9)
        np.testing.assert_allclose(local, part.pos, atol=1e-6)
    assert len(CLASS_NAMES) == 24 == len(set(CLASS_NAMES))


def two_objects_scene():
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=BOX, size=[0.5, 0.5, 0.01], pos=[0, 0, -0.01])
    truth = {}
    for name, x in (("sponge", -0.05), ("apple", 0.05)):
        cls = object_class(name)
        add_object(spec.worldbody.add_body(name=name, pos=[x, 0.0, 0.04]), cls)
        truth[name] = np.array([x, 0.0])
    add_camera(spec, [0.0, 0.0, 0.42], [0.0, 0.0, 0.0])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, truth


def test_clustering_separates_two_objects_on_a_table():
    model, data, truth = two_objects_scene()
    depth, k, pose = render(model, data, "test_camera")
    detector = ObjectDetector(OPEN, None)
    cloud = detector.segment(depth, k, pose)
    clusters = detector.clusters(cloud)
    assert len(clusters) == 2  # the table plane went with RANSAC
    centres = sorted((c.mean(axis=0) for c in clusters), key=lambda c: c[0])  # by x: the sponge first
    for centre, name in zip(centres, ("sponge", "apple")):
        assert np.linalg.norm(centre[:2] - truth[name]) < 0.01
    assert all(v >= 0 for v in detector.stage_seconds.values()) and detector.frames == 1


@pytest.fixture(scope="module")
def classifier():
    return load_classifier()


def test_the_fit_is_cached_on_disk_bit_for_bit(tmp_path, monkeypatch):
    """A new process reads the SVM's numpy evaluation instead of fitting again; an unreadable cache is fitted
    again."""
    monkeypatch.setenv("ISOT_CACHE_DIR", str(tmp_path))
    fitted = load_classifier.__wrapped__()
    (cache,) = tmp_path.glob("detector-*.npz")
    cached = load_classifier.__wrapped__()
    assert fitted.pipeline is not None and cached.pipeline is None
    with np.load(models.DEFAULT_DIR / models.DETECTOR_DATASET) as data:
        features = data["features"][~data["train_mask"]][:300]
    np.testing.assert_array_equal(cached.probabilities(features), fitted.probabilities(features))
    # the numpy evaluation is scikit-learn's predict_proba to round-off
    np.testing.assert_allclose(fitted.probabilities(features), fitted.pipeline.predict_proba(features), atol=1e-10)
    assert (cached.class_names, cached.feature_params) == (fitted.class_names, fitted.feature_params)
    cache.write_bytes(b"torn")
    assert load_classifier.__wrapped__().pipeline is not None


def test_classifier_beats_the_goal_on_held_out_views():
    with np.load(models.DEFAULT_DIR / models.DETECTOR_DATASET) as data:
        features, labels, train = data["features"], data["labels"], data["train_mask"]
        pipeline = fit_classifier(features[train], labels[train], int(data["seed"]))
    accuracy = np.mean(classify(pipeline, features[~train])[0] == labels[~train])
    assert accuracy >= 0.9


def test_detect_is_deterministic(classifier):
    model, data, _ = two_objects_scene()
    depth, k, pose = render(model, data, "test_camera")
    detector = ObjectDetector(OPEN, classifier)
    first, second = detector.detect(depth, k, pose), detector.detect(depth, k, pose)
    assert len(first) == len(second) == 2
    for a, b in zip(first, second):
        assert a.label == b.label and a.score == b.score and a.n_points == b.n_points
        for x, y in zip(a[2:], b[2:]):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize(
    "task, label, site, body",
    [("bolt_nut", "nut_bolt", "nut_center", "nut"), ("marker_cap", "marker_cap", "cap_center", "cap")],
)
def test_finds_the_task_object_on_the_table(classifier, task, label, site, body):
    spec = build_spec(task)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    target = data.site(site).xpos.copy()
    elevation = np.deg2rad(35.0)  # the whole object in view: an elongated cluster
    direction = np.array([-np.cos(elevation) * np.sqrt(0.5), -np.cos(elevation) * np.sqrt(0.5), np.sin(elevation)])
    add_camera(spec, target + 0.3 * direction, target)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    depth, k, pose = render(model, data, "test_camera")
    found = locate(ObjectDetector(DetectionParams(), classifier).detect(depth, k, pose), label)
    assert found is not None
    assert np.linalg.norm(found.grasp - data.site(site).xpos) < 0.01
    assert abs(found.axis @ data.body(body).xmat.reshape(3, 3)[:, 2]) > np.cos(np.deg2rad(10))


def test_missing_dataset_and_foreign_parameters_are_errors(tmp_path, classifier):
    with pytest.raises(DetectorError, match="isot train detector"):
        load_classifier(tmp_path / "none.npz")
    with pytest.raises(DetectorError, match="voxel_size"):
        ObjectDetector(DetectionParams(voxel_size=0.01), classifier)
