"""perception/pipeline.py: the detection stage's schedule (captures at its rate, publication ``delay`` later), its
smoothing window, its hold through missed frames, its focus on the tracked wrist, and the states it runs in."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from isot_cli import constants as C
from isot_cli.agents.leader import Leader, draw_leader
from isot_cli.errors import InputError
from isot_cli.models.robot import load_robot
from isot_cli.models.scene import load_scene, reset_home
from isot_cli.perception.ground_truth import GroundTruthPerception
from isot_cli.perception.pipeline import DetectionStage, PipelinePerception
from isot_cli.trial.collab import place_objects
from isot_cli.trial.plan import sensor_timing
from isot_cli.trial.runner import load_task

PANDA = load_robot()

#: The bolt with its nut, moved from its place on the table to below the detection camera of the robot at home.
UNDER_CAMERA_DX = 0.05  # [m] beside the camera axis: a view from straight above sees the nut, not the shank


@pytest.fixture(scope="module")
def task():
    return load_task(C.TASKS_DIR / "bolt_nut.yaml")


@pytest.fixture(scope="module")
def model(task):
    return load_scene(task.scene).model


def scene_data(model, task, in_view: bool) -> mujoco.MjData:
    """The robot at home; the object where it stands in the scene (out of the camera's view), or below the
    camera."""
    data = mujoco.MjData(model)
    reset_home(model, data)
    mujoco.mj_forward(model, data)
    if in_view:
        camera, site = data.cam_xpos[model.cam(C.DETECTION_CAMERA).id], data.site(task.object.grasp_site).xpos
        place_objects(
            model, data, task.object, np.array([camera[0] + UNDER_CAMERA_DX - site[0], camera[1] - site[1], 0.0])
        )
    return data


def stage_for(model, task, **changes) -> DetectionStage:
    """A stage with the task's detection settings and ``changes``; ``stage.captures`` lists the simulation time of
    every frame it rendered."""
    stage = DetectionStage(model, task.perception.detection.model_copy(update=changes), np.random.default_rng(0))
    stage.captures = []
    render = stage.camera.render

    def counted(data):
        stage.captures.append(float(data.time))
        return render(data)

    stage.camera.render = counted
    return stage


def run(stage: DetectionStage, data: mujoco.MjData, start: float, stop: float, focus=None) -> list:
    """Step the stage at every physics tick of [start, stop); (time, published sighting) after each."""
    published = []
    for tick in range(int(round(start / stage.timestep)), int(round(stop / stage.timestep))):
        data.time = tick * stage.timestep
        stage.step(data, focus)
        published.append((data.time, stage.current))
    return published


def test_the_stage_captures_at_its_rate_and_publishes_delay_later(model, task):
    data = scene_data(model, task, in_view=True)
    spec = task.perception.detection
    stage = stage_for(model, task)
    published = run(stage, data, 0.0, 0.2)
    period = 1.0 / spec.rate
    np.testing.assert_allclose(stage.captures, np.arange(0.0, 0.2 - 1e-9, period), atol=1e-9)
    first = next(t for t, seen in published if seen is not None)
    assert first == pytest.approx(spec.delay, abs=1e-9)  # nothing is known before the first frame is processed
    grasp = data.site(task.object.grasp_site).xpos
    seen = published[-1][1]
    assert np.linalg.norm(seen.grasp_point - grasp) < 0.012
    assert seen.axis[2] > np.cos(np.deg2rad(10.0))  # the bolt stands upright

    faster = stage_for(model, task, rate=50.0, delay=0.1)
    published = run(faster, data, 0.0, 0.12)
    np.testing.assert_allclose(faster.captures, np.arange(0.0, 0.12 - 1e-9, 0.02), atol=1e-9)
    assert next(t for t, seen in published if seen is not None) == pytest.approx(0.1, abs=1e-9)


def test_the_published_point_is_the_median_of_the_window(model, task):
    data = scene_data(model, task, in_view=True)
    stage = stage_for(model, task, window=3)
    run(stage, data, 0.0, 0.25)  # 7 frames, 6 published
    assert len(stage.recent) == 3 and len({tuple(s.grasp_point) for s in stage.recent}) == 3  # the depth noise
    np.testing.assert_array_equal(stage.current.grasp_point, np.median([s.grasp_point for s in stage.recent], axis=0))
    stage.reset()
    assert stage.current is None and not stage.recent and not stage.queue


def test_no_detection_publishes_nothing_and_a_lost_object_is_held_then_dropped(model, task):
    stage = stage_for(model, task)
    published = run(stage, scene_data(model, task, in_view=False), 0.0, 0.1)
    assert len(stage.captures) == 3 and all(seen is None for _, seen in published)

    spec = task.perception.detection
    stage = stage_for(model, task)
    run(stage, scene_data(model, task, in_view=True), 0.0, 0.1)  # frames at 0, 0.04 and 0.08 s
    assert stage.current is not None
    published = run(stage, scene_data(model, task, in_view=False), 0.1, 0.5)  # the object is gone
    seen_at = stage.last_seen
    assert seen_at == pytest.approx(0.08 + spec.delay)  # the last frame that saw it, published delay later
    assert all(seen is not None for t, seen in published if t < seen_at + spec.hold - 1e-6)  # held ...
    assert all(seen is None for t, seen in published if t > seen_at + spec.hold + 1.0 / spec.rate)  # ... dropped
    assert not stage.recent


def test_another_class_in_view_is_no_sighting_and_an_unknown_class_is_refused(model, task):
    stage = stage_for(model, task, object_class="marker_cap")
    published = run(stage, scene_data(model, task, in_view=True), 0.0, 0.1)
    assert len(stage.captures) == 3 and all(seen is None for _, seen in published)
    with pytest.raises(InputError, match="'bogus' is not a detector class"):
        stage_for(model, task, object_class="bogus")


def test_the_stage_looks_only_near_the_tracked_wrist(model, task):
    data = scene_data(model, task, in_view=True)
    grasp = data.site(task.object.grasp_site).xpos.copy()
    far = grasp + [0.0, 0.5, 0.0]
    assert run(stage_for(model, task), data, 0.0, 0.05, focus=far)[-1][1] is None
    assert run(stage_for(model, task), data, 0.0, 0.05, focus=grasp)[-1][1] is not None
    assert run(stage_for(model, task), data, 0.0, 0.05, focus=np.full(3, np.nan))[-1][1] is not None  # untracked
    assert run(stage_for(model, task, focus_on_wrist=False), data, 0.0, 0.05, focus=far)[-1][1] is not None


def test_the_pipeline_detects_only_in_the_states_it_is_active_in(task):
    """``detection.active: [pregrasp, grasp]`` in the bolt task: in home nothing is rendered and nothing is
    published; each state localizes afresh."""
    assert list(task.perception.detection.active) == ["pregrasp", "grasp"]
    task = load_task(
        C.TASKS_DIR / "bolt_nut.yaml", ["perception.detection.focus_on_wrist=false", "perception.realism=ideal"]
    )  # no leader
    model = copy.deepcopy(load_scene(task.scene, timing=sensor_timing(task.perception)).model)
    data = scene_data(model, task, in_view=True)
    leader = Leader(model, data, task.leader, task.object, draw_leader(task.leader, np.random.default_rng(0)))
    truth = GroundTruthPerception(
        model, data, leader, task.object.grasp_body, task.object.grasp_site, pad_bodies=PANDA.fingers
    )
    perception = PipelinePerception(model, task.perception, task.leader.side, truth, np.random.default_rng(0))
    renders = []
    render = perception.detection.camera.render
    perception.detection.camera.render = lambda d: renders.append(d.time) or render(d)
    try:

        def at(t, state):
            data.time = t
            return perception.signals(data, state)

        home = [at(k * 0.01, "home") for k in range(10)]  # 0 ... 0.09 s
        assert not renders and all(s["object_visible"] == 0.0 and np.isnan(s["object_x"]) for s in home)
        pregrasp = [at(0.1 + k * 0.01, "pregrasp") for k in range(6)]  # 0.1 ... 0.15 s: a frame at 0.12 s
        assert renders == pytest.approx([0.12])
        assert [s["object_visible"] for s in pregrasp] == [0.0] * 6  # the 0.12 s frame is published at 0.16 s
        seen = at(0.16, "pregrasp")
        assert seen["object_visible"] == 1.0 and np.isfinite([seen[f"object_{c}"] for c in "xyz"]).all()
        assert at(0.17, "grasp")["object_visible"] == 0.0  # a new state: the last approach's sighting is gone
        assert at(0.2, "grasp")["object_visible"] == 0.0 and at(0.24, "grasp")["object_visible"] == 1.0
        assert at(0.25, "manipulate")["object_visible"] == 0.0
        assert renders == pytest.approx([0.12, 0.16, 0.2, 0.24])
    finally:
        perception.close()


def test_under_lab_realism_the_log_records_each_frames_keypoints_and_the_calibration_drawn(task):
    from isot_cli.perception.sensor_errors.keypoints import classify

    task = load_task(C.TASKS_DIR / "bolt_nut.yaml", ["perception.realism=lab"])
    model = copy.deepcopy(load_scene(task.scene, timing=sensor_timing(task.perception)).model)
    data = scene_data(model, task, in_view=False)
    leader = Leader(model, data, task.leader, task.object, draw_leader(task.leader, np.random.default_rng(0)))
    truth = GroundTruthPerception(
        model, data, leader, task.object.grasp_body, task.object.grasp_site, pad_bodies=PANDA.fingers
    )
    perception = PipelinePerception(
        model, task.perception, task.leader.side, truth, np.random.default_rng(0), np.random.default_rng(1)
    )
    try:
        for k in range(101):  # 0 ... 1 s at the signal rate
            data.time = k * 0.01
            perception.signals(data, "home")
        log = perception.log_arrays()
    finally:
        perception.close()
    assert log["keypoints_t"] == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    assert log["keypoints_true_px"].shape == log["keypoints_measured_px"].shape == (6, 18, 2)
    classes = classify(log["keypoints_measured_px"], log["keypoints_true_px"], log["keypoints_scale_px"][:, None])
    assert classes.shape == (6, 18) and (classes == 0).mean() > 0.5  # mostly good, recomputable from the log
    assert np.linalg.norm(log["calibration_hand_eye"][:3]) > 0 and np.linalg.norm(log["calibration_tracking"][3:]) > 0


def test_tracked_frames_search_the_last_sighting_and_every_nth_frame_is_full(model, task, monkeypatch):
    data = scene_data(model, task, in_view=True)
    stage = stage_for(model, task, method="tracked", reclassify_frames=3)
    calls = []
    detect = stage.detector.detect
    monkeypatch.setattr(stage.detector, "detect", lambda *a, **kw: calls.append(kw) or detect(*a, **kw))
    grasp = data.site(task.object.grasp_site).xpos.copy()
    run(stage, data, 0.0, 0.28, focus=grasp)  # 7 frames
    kinds = ["tracked" if kw.get("known") else "full" for kw in calls]
    # the first sighting is confirmed by the second frame; then two tracked frames to each full one
    assert kinds == ["full", "full", "tracked", "tracked", "full", "tracked", "tracked"]
    tracked = calls[2]
    assert tracked["radius"] == task.perception.detection.track_radius
    assert np.linalg.norm(tracked["focus"] - grasp) < 0.03  # around the object, not the wrist given
    assert stage.current is not None and np.linalg.norm(stage.current.grasp_point - grasp) < 0.012

    calls.clear()
    stage = stage_for(model, task, method="full")
    monkeypatch.setattr(stage.detector, "detect", lambda *a, **kw: calls.append(kw) or detect(*a, **kw))
    run(stage, data, 0.0, 0.12, focus=grasp)
    assert len(calls) == 3 and not any(kw.get("known") for kw in calls)


def test_a_miss_makes_the_next_frame_full(model, task):
    stage = stage_for(model, task, method="tracked")
    run(stage, scene_data(model, task, in_view=True), 0.0, 0.05)
    assert stage.known
    empty = scene_data(model, task, in_view=False)
    run(stage, empty, 0.05, 0.09)  # a tracked frame at 0.08 s misses the object
    assert not stage.known and stage.tracked_frames == 1
    run(stage, empty, 0.09, 0.13)
    assert stage.tracked_frames == 0  # the frame at 0.12 s was a full one


def test_a_sighting_that_jumps_is_not_tracked(model, task):
    """A located object farther than track_gate from the frame before's (a misclassified cluster, or this one moved
    5 cm) makes the next frame a full one."""
    stage = stage_for(model, task, method="tracked")
    data = scene_data(model, task, in_view=True)
    run(stage, data, 0.0, 0.05)  # frames at 0 and 0.04 s: confirmed
    assert stage.known
    place_objects(model, data, task.object, np.array([0.05, 0.0, 0.0]))
    run(stage, data, 0.05, 0.09)  # the tracked frame at 0.08 s finds it 5 cm away
    assert stage.tracked_frames == 1 and np.isfinite(stage.anchor).all() and not stage.known
    run(stage, data, 0.09, 0.13)
    assert stage.tracked_frames == 0 and stage.known  # full at 0.12 s, and it confirms the new place
