import mujoco
import numpy as np
import pytest

from isot_cli import constants as C
from isot_cli.config.experiment import TrackingSpec
from isot_cli.models.scene import SensorTiming, build_spec, reset_home
from isot_cli.perception.tracking import SkeletonTracker, gestures

SPEC = TrackingSpec()
WRIST = C.COCO18_KEYPOINTS.index("r_wrist")


def _tracked_scene(occluder: bool = False):
    spec = build_spec("bolt_nut", timing=SensorTiming(1 / SPEC.rate, SPEC.delay, 0.0, 0.0))
    if occluder:  # a board on a mocap body, parked out of view
        body = spec.worldbody.add_body(name="board", mocap=True, pos=[5, 5, 5])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.06, 0.06, 0.005], contype=0, conaffinity=0)
    model = spec.compile()
    data = mujoco.MjData(model)
    reset_home(model, data)
    return model, data


def _run(model, data, tracker, seconds, on_frame=None):
    frames = []
    for tick in range(int(round(seconds / model.opt.timestep))):
        if tick % 10 == 0:
            tracker.capture(data)
            frame = tracker.update(data)
            if frame is not None:
                frames.append((data.time, frame))
                if on_frame is not None:
                    on_frame(frame)
        mujoco.mj_step(model, data)
    return frames


def test_frames_arrive_at_the_rate_after_the_latency():
    model, data = _tracked_scene()
    tracker = SkeletonTracker(model, SPEC, np.random.default_rng(0))
    frames = _run(model, data, tracker, 1.5)
    captures = [f.capture_time for _, f in frames]
    assert np.allclose(np.diff(captures), 1 / SPEC.rate)
    assert all(SPEC.delay <= t - f.capture_time <= SPEC.delay + 0.011 for t, f in frames)


def test_tracked_wrist_follows_the_keypoint_site():
    """At home the wrist hangs just below the table's edge, which hides part of it: some noisy pixels read the
    table's depth, so a frame's error is a few centimetres at worst; without noise the error is the limb-radius
    model's."""
    model, data = _tracked_scene()
    truth = data.site_xpos[model.site(C.LEADER + "r_wrist").id]
    exact = SkeletonTracker(
        model, SPEC.model_copy(update={"pixel_noise": 0.0, "depth_noise": 0.0}), np.random.default_rng(0)
    )
    _run(model, data, exact, 1.0)
    assert np.linalg.norm(exact.keypoint("r_wrist") - truth) < 0.01
    medians, final = [], []
    for seed in range(5):
        model, data = _tracked_scene()
        noisy = SkeletonTracker(model, SPEC, np.random.default_rng(seed))
        errors = []
        _run(model, data, noisy, 3.0, lambda f, errors=errors: errors.append(np.linalg.norm(f.measured[WRIST] - truth)))
        medians.append(np.median(errors))
        final.append(np.linalg.norm(noisy.keypoint("r_wrist") - truth))
    assert np.median(medians) < 0.02 and max(medians) < 0.05
    assert np.median(final) < 0.03 and max(final) < 0.08


def test_ray_cast_depth_is_the_rendered_depth():
    """The tracker reads the depth image only at the keypoints' windows and ray-casts those pixels; away from
    silhouettes (where the renderer's multisampling blends two surfaces) it equals the rendered image."""
    model, data = _tracked_scene()
    for _ in range(300):
        mujoco.mj_step(model, data)
    tracker = SkeletonTracker(model, SPEC, np.random.default_rng(0))
    rendered = tracker.camera.render(data)
    k = tracker.camera.intrinsics
    v, u = np.mgrid[0 : k.height : 3, 0 : k.width : 3]
    cast = tracker.camera.depth_at(data, u.ravel(), v.ravel())
    image = rendered[v.ravel(), u.ravel()]
    hit = np.isfinite(cast)
    assert hit.mean() > 0.2 and np.all(image[~hit] > 10.0)  # no surface: the far plane
    error = np.abs(cast[hit] - image[hit])
    assert np.median(error) < 1e-4 and np.mean(error < 0.005) > 0.99


@pytest.mark.parametrize("reacquire_frames", [0, 2])
def test_an_occluded_keypoint_is_rejected_and_holds_its_estimate(reacquire_frames):
    """The board is steady, so re-acquisition would accept it, but it lies in front of the wrist's estimate."""
    model, data = _tracked_scene(occluder=True)
    exact = {"pixel_noise": 0.0, "depth_noise": 0.0, "reacquire_frames": reacquire_frames}
    tracker = SkeletonTracker(model, SPEC.model_copy(update=exact), np.random.default_rng(0))
    _run(model, data, tracker, 1.0)
    held = tracker.keypoint("r_wrist").copy()
    assert tracker.last_frame.accepted[WRIST]
    camera = model.cam(C.TRACKING_CAMERA).id
    wrist = data.site_xpos[model.site(C.LEADER + "r_wrist").id]
    data.mocap_pos[0] = data.cam_xpos[camera] + 0.6 * (wrist - data.cam_xpos[camera])  # in the line of sight
    data.mocap_quat[0] = [1, 0, 0, 0]
    frames = _run(model, data, tracker, 1.0)
    assert all(f.occluded[WRIST] and not f.accepted[WRIST] for _, f in frames[1:])
    assert np.allclose(tracker.keypoint("r_wrist"), held)


def _background_wrist(tracker, frames: int):
    """The wrist's pixel window reads the far background in the first ``frames`` captures: a 2-D detector's miss
    that persists."""
    capture = tracker.capture

    def missed(data):
        taken = capture(data)
        if taken and max(tracker.captures) < frames:
            tracker.captures[max(tracker.captures)].windows[WRIST] = 2.9
        return taken

    tracker.capture = missed


def _forearm(model, data):
    wrist, elbow = (data.site_xpos[model.site(C.LEADER + f"r_{k}").id] for k in ("wrist", "elbow"))
    return float(np.linalg.norm(wrist - elbow))


def test_a_detector_miss_in_the_calibration_frames_is_no_bone():
    """Three of the five calibration frames put the wrist on the background, about 2 m from the elbow: longer than
    any human bone, they are left out of the bone's calibration and of the wrist's estimate (without the check,
    their median spoils both)."""
    exact = {"pixel_noise": 0.0, "depth_noise": 0.0, "calibration_frames": 5}
    for max_bone, calibrated in ((SPEC.max_bone, True), (10.0, False)):
        model, data = _tracked_scene()
        tracker = SkeletonTracker(
            model, SPEC.model_copy(update=exact | {"max_bone": max_bone}), np.random.default_rng(0)
        )
        _background_wrist(tracker, 3)
        _run(model, data, tracker, 1.0)
        truth = data.site_xpos[model.site(C.LEADER + "r_wrist").id]
        assert tracker.calibrated
        bone_error = abs(tracker.bones[WRIST] - _forearm(model, data))
        assert bool(bone_error < 0.05) == calibrated, bone_error
        assert bool(np.linalg.norm(tracker.keypoint("r_wrist") - truth) < 0.03) == calibrated


def test_a_steady_keypoint_rejected_by_a_spoilt_bone_is_reacquired():
    exact = {"pixel_noise": 0.0, "depth_noise": 0.0}
    for reacquire_frames in (0, 2):
        model, data = _tracked_scene()
        tracker = SkeletonTracker(
            model, SPEC.model_copy(update=exact | {"reacquire_frames": reacquire_frames}), np.random.default_rng(0)
        )
        _run(model, data, tracker, 1.0)
        tracker.bones[WRIST] = 1.0  # as if a detector error had persisted over the calibration
        frames = _run(model, data, tracker, 1.0)
        rejected = [not f.accepted[WRIST] for _, f in frames]
        if reacquire_frames == 0:
            assert all(rejected) and tracker.bones[WRIST] == 1.0
        else:
            assert rejected[:2] == [True, False] and not any(rejected[2:])
            assert frames[1][1].reacquired[WRIST]
            assert abs(tracker.bones[WRIST] - _forearm(model, data)) < 0.05


@pytest.mark.parametrize(
    "wrist_z, expected", [(-0.09, (False, False, True)), (0.12, (True, False, False)), (0.48, (False, True, False))]
)
def test_gestures_from_wrist_and_shoulder_heights(wrist_z, expected):
    home = np.array([0.59, 0.68, -0.09])
    shoulder = np.array([0.5, 0.6, 0.49])
    assert tuple(gestures(SPEC, np.array([0.59, 0.68, wrist_z]), shoulder, home)) == expected


ELBOW, LEFT_WRIST = C.COCO18_KEYPOINTS.index("r_elbow"), C.COCO18_KEYPOINTS.index("l_wrist")


class _Inversion:
    """The tracker's noise stream with no noise but the right wrist's pixel displaced onto the left wrist's: a
    2-D detector's left/right inversion that persists (the leader stands still at home)."""

    def __init__(self, model, data):
        from isot_cli.perception.camera import DepthCamera, project, to_camera

        camera = DepthCamera(model, C.TRACKING_CAMERA)
        sites = [model.site(C.LEADER + k).id for k in ("r_wrist", "l_wrist")]
        right, left = project(camera.intrinsics, to_camera(camera.pose(data), data.site_xpos[sites]))
        camera.close()
        self.offset, self.on = left - right, True

    def normal(self, loc, scale, size):
        noise = np.zeros(size)
        if self.on and size == (len(C.COCO18_KEYPOINTS), 2):
            noise[WRIST] = self.offset
        return noise


def test_an_inverted_wrist_measured_beside_its_counterpart_is_not_used():
    """Reported at the left wrist's pixel, the right wrist is measured where the left one is: one detection
    reported twice. After calibration, with the duplicate check neither wrist is used; without it the right
    wrist's estimate is the left wrist."""
    for radius, used in ((0.1, False), (0.0, True)):
        model, data = _tracked_scene()
        inversion = _Inversion(model, data)
        tracker = SkeletonTracker(model, SPEC.model_copy(update={"duplicate_radius": radius}), inversion)
        frames = _run(model, data, tracker, 1.5)[SPEC.calibration_frames :]  # (in calibration: wrong_side)
        assert all(f.accepted[WRIST] == used and f.duplicate[WRIST] != used for _, f in frames)
        assert all(f.accepted[LEFT_WRIST] == used for _, f in frames)
        on_left = np.linalg.norm(tracker.keypoint("r_wrist") - tracker.keypoint("l_wrist")) < 0.03
        assert bool(on_left) == used and np.isfinite(tracker.keypoint("r_wrist")).all() == used


def test_in_the_calibration_pose_a_keypoint_on_the_wrong_side_is_not_calibrated(monkeypatch):
    """The inversion of the calibration frames, with the left wrist not measured (its window out of the image):
    the duplicate check cannot see it, the midplane test does. Without it the right wrist's estimate and its
    bone are calibrated on the left wrist, and the true wrist then fails the bone check."""
    from isot_cli.perception import tracking

    truth_errors = []
    for side_test in (True, False):
        if not side_test:
            monkeypatch.setattr(tracking, "wrong_side", lambda measured, duplicate: np.zeros(len(measured), bool))
        model, data = _tracked_scene()
        inversion = _Inversion(model, data)
        tracker = SkeletonTracker(model, SPEC.model_copy(update={"duplicate_radius": 0.1}), inversion)
        capture = tracker.capture

        def unseen_left_wrist(data, capture=capture, tracker=tracker):
            taken = capture(data)
            if taken:
                tracker.captures[max(tracker.captures)].windows[LEFT_WRIST] = np.nan
            return taken

        tracker.capture = unseen_left_wrist
        _run(model, data, tracker, 1.0)  # the five calibration frames
        assert tracker.calibrated
        inversion.on = False  # the detector finds the right wrist again
        _run(model, data, tracker, 1.5)
        truth = data.site_xpos[model.site(C.LEADER + "r_wrist").id]
        truth_errors.append(float(np.linalg.norm(tracker.keypoint("r_wrist") - truth)))
    assert truth_errors[0] < 0.03 and truth_errors[1] > 0.2, truth_errors


def test_a_keypoint_whose_parent_was_not_measured_is_checked_against_nothing_stale():
    """The elbow is not measured (its window out of the image) and its held estimate is 0.3 m off, as after a
    fast movement it missed: the wrist's bone to that estimate is wrong, but the wrist is not in front of its own
    estimate (no occluder), so it is accepted. The elbow measured again, the wrist fits it."""
    exact = {"pixel_noise": 0.0, "depth_noise": 0.0}
    model, data = _tracked_scene()
    tracker = SkeletonTracker(model, SPEC.model_copy(update=exact), np.random.default_rng(0))
    _run(model, data, tracker, 1.0)
    capture = tracker.capture

    def unseen_elbow(data):
        taken = capture(data)
        if taken:
            tracker.captures[max(tracker.captures)].windows[ELBOW] = np.nan
        return taken

    tracker.capture = unseen_elbow
    tracker.keypoints[ELBOW] += [0.0, 0.0, 0.3]
    frames = _run(model, data, tracker, 1.0)
    assert all(not f.accepted[ELBOW] and f.accepted[WRIST] and not f.occluded[WRIST] for _, f in frames)
