"""The eye-in-hand detection pipeline: clustering, classification, determinism and task-object localization."""

from __future__ import annotations

import time

import mujoco
import numpy as np
import pytest

from isot_cli.models.scene import build_spec, load_scene
from isot_cli.perception import detection as detection_module
from isot_cli.perception import store
from isot_cli.perception.camera import DepthCamera
from isot_cli.perception.classifier import DetectorError, classify, load_classifier
from isot_cli.perception.detection import ObjectDetector, locate, match
from isot_cli.perception.detection_training import _look_at, fit_classifier, fit_dataset
from isot_cli.perception.features import DetectionParams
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
    start = time.perf_counter()
    cloud = detector.segment(depth, k, pose)
    elapsed = time.perf_counter() - start
    clusters = detector.clusters(cloud)
    assert len(clusters) == 2  # the table plane went with RANSAC
    centres = sorted((c.mean(axis=0) for c in clusters), key=lambda c: c[0])  # by x: the sponge first
    for centre, name in zip(centres, ("sponge", "apple")):
        assert np.linalg.norm(centre[:2] - truth[name]) < 0.01
    # segment ran the four stages before classify, each once and inside the call's wall time
    seconds = detector.stage_seconds
    assert all(seconds[stage] > 0.0 for stage in ("cloud", "filter", "ransac", "cluster"))
    assert seconds["classify"] == 0.0 and sum(seconds.values()) <= elapsed and detector.frames == 1


def test_a_cloud_smaller_than_a_table_is_not_fitted_a_plane(monkeypatch):
    """The plane is removed only when its inliers span plane_min_size; a cloud that spans less is not fitted at
    all (the tracked frames' small balls), and keeps its points."""
    model, data, truth = two_objects_scene()
    depth, k, pose = render(model, data, "test_camera")
    fits = []
    ransac = detection_module.ransac_plane
    monkeypatch.setattr(detection_module, "ransac_plane", lambda *a: fits.append(1) or ransac(*a))
    detector = ObjectDetector(OPEN, None)
    focus = np.array([*truth["sponge"], 0.0])
    small = detector.segment(depth, k, pose, focus=focus, radius=0.1)  # the sponge and a disc of table
    assert not fits and np.ptp(small.points[:, 2]) > 0.03 and (np.abs(small.points[:, 2]) < 0.002).any()
    detector.segment(depth, k, pose)
    assert fits == [1]


@pytest.fixture(scope="module")
def classifier():
    return load_classifier()


def test_the_shipped_model_is_the_fit_of_the_shipped_dataset(classifier):
    """The model file holds what ``isot train detector`` fits from the shipped dataset (to round-off across
    library versions, bit for bit within the lock), and its numpy evaluation is scikit-learn's predict_proba."""
    dataset = store.DEFAULT_DIR / store.DETECTOR_DATASET
    refit = fit_dataset(dataset).model
    assert (refit.class_names, refit.feature_params) == (classifier.class_names, classifier.feature_params)
    with np.load(dataset) as data:
        features, labels, train = data["features"], data["labels"], data["train_mask"]
    held_out = features[~train][:300]
    np.testing.assert_allclose(refit.probabilities(held_out), classifier.probabilities(held_out), atol=1e-6)
    pipeline = fit_classifier(features[train], labels[train], int(np.load(dataset)["seed"]))
    svm = pipeline.steps[-1][1].calibrated_classifiers_[0].estimator
    scaled = pipeline.steps[0][1].transform(features[train])
    assert svm.gamma == pytest.approx(1.0 / (features.shape[1] * scaled.var()), rel=1e-12)  # gamma="scale"
    np.testing.assert_allclose(refit.probabilities(held_out), pipeline.predict_proba(held_out), atol=1e-10)


def test_classifier_beats_the_goal_on_held_out_views(classifier):
    with np.load(store.DEFAULT_DIR / store.DETECTOR_DATASET) as data:
        features, labels, train = data["features"], data["labels"], data["train_mask"]
    accuracy = np.mean(classify(classifier.probabilities, features[~train])[0] == labels[~train])
    assert accuracy >= 0.9


def test_a_run_reads_the_model_without_scikit_learn(tmp_path):
    """Loading the shipped models imports no scikit-learn module (a subprocess, fresh imports; after Open3D, since
    Open3D 0.19 itself imports scikit-learn)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import open3d\n"
        "before = {m for m in sys.modules if m.split('.')[0] == 'sklearn'}\n"
        "from isot_cli.perception.classifier import load_classifier\n"
        "from isot_cli.perception.tactile import load_tactile_model\n"
        "load_classifier(); load_tactile_model()\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'sklearn' and m not in before))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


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


def test_a_matched_cluster_keeps_its_class_without_features(classifier, monkeypatch):
    model, data, _ = two_objects_scene()
    depth, k, pose = render(model, data, "test_camera")
    detector = ObjectDetector(OPEN, classifier)
    first = detector.detect(depth, k, pose)
    relabelled = [d._replace(label=f"was_{d.label}", score=0.5) for d in first]
    calls = []
    features = detection_module.cluster_features
    monkeypatch.setattr(detection_module, "cluster_features", lambda *a: calls.append(1) or features(*a))
    tracked = detector.detect(depth, k, pose, known=relabelled[:1], gate=0.01)
    assert len(calls) == 1  # only the unmatched cluster is classified
    by_label = {d.label: d for d in tracked}
    assert set(by_label) == {relabelled[0].label, first[1].label}
    np.testing.assert_array_equal(by_label[relabelled[0].label].centroid, first[0].centroid)
    assert by_label[relabelled[0].label].score == 0.5


def test_match_gates_on_distance_and_size(classifier):
    model, data, _ = two_objects_scene()
    known = ObjectDetector(OPEN, classifier).detect(*render(model, data, "test_camera"))[0]
    shape = detection_module.Shape(known.centroid + [0.02, 0.0, 0.0], known.axis, known.extent, known.top)
    assert match(shape, [known], 0.025) is known
    assert match(shape, [known], 0.015) is None  # too far
    assert match(shape._replace(extent=1.6 * known.extent), [known], 0.025) is None  # another size
    assert match(shape._replace(extent=1.4 * known.extent), [known], 0.025) is known
    assert match(shape, [], 1.0) is None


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
    np.savez(tmp_path / "old.npz", layout=1, features=77)
    with pytest.raises(DetectorError, match="layout 1 on 77 features"):
        load_classifier(tmp_path / "old.npz")
    with pytest.raises(DetectorError, match="voxel_size"):
        ObjectDetector(DetectionParams(voxel_size=0.01), classifier)
