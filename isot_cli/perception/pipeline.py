"""``perception: pipeline`` - the paper's three pipelines, each at its own rate and latency, active in its states.

* tracking camera, 5 Hz: :class:`~isot_cli.perception.tracking.SkeletonTracker` -> the leader's wrist and gestures;
* detection camera, 25 Hz: :class:`~isot_cli.perception.detection.ObjectDetector` -> the object's grasp point
  and axis (published ``delay`` after capture);
* tactile sensors, at the control rate: :class:`~isot_cli.perception.tactile.TactilePerception` -> contact,
  grip force and the friction-cone ratio.

The ground-truth oracle runs alongside as the *instrument*: the trial log's contact forces and the leader's own
perception of the follower's grasp (a person feels the robot take the load) come from it, never the robot's
decisions. A pipeline that is inactive in the current state publishes nothing (NaN / 0).
"""

from __future__ import annotations

import time
from collections import deque
from typing import NamedTuple

import mujoco
import numpy as np
import numpy.typing as npt

from isot_cli import constants as C
from isot_cli.config.experiment import DetectionSpec, DetectorSettings, PerceptionSpec
from isot_cli.config.sensing import CalibrationErrors
from isot_cli.errors import InputError, Problem
from isot_cli.perception.camera import DepthCamera, intrinsics
from isot_cli.perception.classifier import load_classifier
from isot_cli.perception.detection import Detection, ObjectDetector, axis_top, grasp_point, locate, object_axis
from isot_cli.perception.features import Shape
from isot_cli.perception.ground_truth import GroundTruthPerception
from isot_cli.perception.sensor_errors.calibration import NO_OFFSET, PoseOffset, draw_offset
from isot_cli.perception.sensor_errors.depth import DepthErrorModel
from isot_cli.perception.sensor_errors.keypoints import KeypointErrorModel
from isot_cli.perception.tactile import TactileEstimate, TactilePerception, load_tactile_model, slip_ratio
from isot_cli.perception.tracking import Gestures, SkeletonTracker, TrackerErrors, gestures

#: Pipeline stages whose cost the trial benchmark reports.
STAGES = ("tracking", "detection_render", "detection", "tactile")


def calibration_errors(spec: CalibrationErrors, rng: np.random.Generator) -> tuple[PoseOffset, PoseOffset]:
    """A trial's (hand-eye, tracking extrinsic) calibration errors, in that order from ``rng``."""
    return draw_offset(spec.hand_eye, spec.scale, rng), draw_offset(spec.tracking_extrinsic, spec.scale, rng)


def active_in(active, state: str) -> bool:
    return active == "all" or state in active


def detector_settings(spec: DetectionSpec) -> DetectorSettings:
    return DetectorSettings(**spec.model_dump(include=set(DetectorSettings.model_fields)))


class ObjectSighting(NamedTuple):
    grasp_point: np.ndarray  #: base frame [m]
    axis: np.ndarray | None  #: unit, base frame, z >= 0; None when too few normals gave one


def object_sighting(
    found: Detection, detections: list[Detection], camera: np.ndarray, spec: DetectionSpec
) -> ObjectSighting:
    """The axis of the object's parts from their surface normals, and the class's grasp point along it (the
    detection's own, along the principal axis, when no axis came out); ``camera``: its position [m]."""
    axis = object_axis(detections, found, spec.axis_prior, spec.axis_face_angle)
    if axis is None:
        return ObjectSighting(np.asarray(found.grasp, dtype=float), None)
    shape = Shape(found.centroid, axis, found.extent, axis_top(found.points, axis))
    return ObjectSighting(grasp_point(found.label, shape, camera), axis)


class SmoothedSighting(NamedTuple):
    """What the stage publishes: the median grasp point of the last ``window`` sightings, and the mean of their
    axes (the prior when none gave one). The object is held still while the follower looks (pregrasp), so the
    window averages the per-frame noise of both."""

    grasp_point: np.ndarray  #: [m]
    axis: np.ndarray  #: unit, z >= 0


def smooth(sightings, prior: npt.ArrayLike) -> SmoothedSighting:
    axes = [s.axis for s in sightings if s.axis is not None]
    total = np.sum(axes, axis=0) if axes else np.asarray(prior, dtype=float)
    return SmoothedSighting(np.median([s.grasp_point for s in sightings], axis=0), total / np.linalg.norm(total))


class DetectionStage:
    """Renders the eye-in-hand depth image at ``rate``, runs the detector, and publishes the task object's
    sighting ``delay`` after the capture.

    With ``method: tracked``, a frame after one that located the object within ``track_gate`` of where the frame
    before located it searches only ``track_radius`` around that sighting and classifies only the clusters that no
    detection of that frame matches (``track_gate``); every ``reclassify_frames``-th frame, and every frame after a
    miss or a jump, is a full one (the wrist's focus ball, every cluster classified)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        spec: DetectionSpec,
        rng: np.random.Generator,
        depth_errors: DepthErrorModel | None = None,
        hand_eye: PoseOffset = NO_OFFSET,
    ):
        """``depth_errors``, ``hand_eye``: the camera's error model and calibration error under ``realism: lab``
        (None: Gaussian ``depth_noise`` and the true pose)."""
        self.spec, self.rng, self.depth_errors, self.hand_eye = spec, rng, depth_errors, hand_eye
        classifier = load_classifier()
        if spec.object_class not in classifier.class_names:
            raise InputError(
                [
                    Problem(
                        "<task>",
                        None,
                        "perception.detection.object_class",
                        f"{spec.object_class!r} is not a detector class (valid: {', '.join(classifier.class_names)})",
                    )
                ]
            )
        self.camera = DepthCamera(model, C.DETECTION_CAMERA)
        self.detector = ObjectDetector(detector_settings(spec), classifier)
        self.period = 1.0 / spec.rate
        self.timestep = model.opt.timestep
        self.queue: deque[tuple[float, ObjectSighting | None]] = deque()
        self.recent: deque[ObjectSighting] = deque(maxlen=spec.window)
        self.current: SmoothedSighting | None = None
        self.last_seen = -np.inf  #: when the current sighting was last confirmed [s]
        self.known: list[Detection] = []  #: the detections of the last frame, when it located the object
        self.anchor = np.full(3, np.nan)  #: the last frame's located object's centroid (NaN: none) [m]
        self.tracked_frames = 0  #: tracked frames since the last full one
        self.seconds = {"detection_render": 0.0, "detection": 0.0}

    def reset(self) -> None:
        self.queue.clear()
        self.recent.clear()
        self.current = None
        self.last_seen = -np.inf
        self.known = []
        self.anchor = np.full(3, np.nan)

    def _detect(self, depth: np.ndarray, pose, wrist: np.ndarray | None) -> tuple[list[Detection], Detection | None]:
        """One frame's detections and the task object among them (see the class docstring for the frame kinds)."""
        spec, k = self.spec, self.camera.intrinsics
        tracked = spec.method == "tracked" and bool(self.known) and self.tracked_frames < spec.reclassify_frames - 1
        if tracked:
            self.tracked_frames += 1
            detections = self.detector.detect(
                depth, k, pose, focus=self.anchor, radius=spec.track_radius, known=self.known, gate=spec.track_gate
            )
        else:
            self.tracked_frames = 0
            usable = spec.focus_on_wrist and wrist is not None and bool(np.all(np.isfinite(wrist)))
            detections = self.detector.detect(depth, k, pose, focus=wrist if usable else None)
        assert spec.object_class is not None, "a detector class: checked on construction"
        found = locate(detections, spec.object_class, spec.min_score)
        # tracked frames follow only a sighting the frame before confirms: one misclassified cluster is not carried
        confirmed = found is not None and bool(np.linalg.norm(found.centroid - self.anchor) <= spec.track_gate)
        self.known = detections if confirmed else []
        self.anchor = found.centroid if found is not None else np.full(3, np.nan)
        return detections, found

    def step(self, data: mujoco.MjData, focus: np.ndarray | None = None) -> None:
        """At a capture instant, detect (only near ``focus``, the tracked wrist, if given); publish what is due."""
        t = data.time
        k = round(t / self.period)
        if abs(t - k * self.period) < 0.5 * self.timestep:
            start = time.perf_counter()
            depth = self.camera.render(data)
            if self.depth_errors is not None:
                depth = self.depth_errors.image(depth, self.rng)
            elif self.spec.depth_noise > 0:
                depth = depth + self.rng.normal(0.0, self.spec.depth_noise, depth.shape).astype(depth.dtype)
            middle = time.perf_counter()
            pose = self.hand_eye.apply(self.camera.pose(data))  # as calibrated
            detections, found = self._detect(depth, pose, focus)
            sighting = None if found is None else object_sighting(found, detections, pose.translation, self.spec)
            self.seconds["detection_render"] += middle - start
            self.seconds["detection"] += time.perf_counter() - middle
            self.queue.append((t + self.spec.delay, sighting))
        while self.queue and self.queue[0][0] <= t + 0.5 * self.timestep:
            _, sighting = self.queue.popleft()
            if sighting is not None:
                self.recent.append(sighting)
                self.current, self.last_seen = smooth(self.recent, self.spec.axis_prior), t
            elif self.current is not None and t - self.last_seen > self.spec.hold:
                self.current = None
                self.recent.clear()


class PipelinePerception:
    """The :class:`~isot_cli.perception.base.Perception` of ``perception.mode: pipeline``: every guard signal from
    the three pipelines (see the module docstring), the oracle alongside as ``truth``."""

    def __init__(
        self,
        model: mujoco.MjModel,
        spec: PerceptionSpec,
        side: str,
        truth: GroundTruthPerception,
        rng: np.random.Generator,
        error_rng: np.random.Generator | None = None,
    ):
        """``spec``: the task's ``perception``; ``side``: the leader's active arm (``r`` or ``l``), the one
        tracked; ``rng``: the stream of every pipeline's noise; ``error_rng``: the stream of the lab error models
        (``realism: lab``; the calibration errors are drawn from it first; default: spawned from ``rng``)."""
        self.spec, self.truth, self.side = spec, truth, side
        if spec.realism == "lab":
            errors = spec.errors
            streams = (error_rng if error_rng is not None else rng).spawn(4)
            self.hand_eye, self.extrinsic = calibration_errors(errors.calibration, streams[0])
            tracking_camera = intrinsics(model, model.cam(C.TRACKING_CAMERA).id)
            detection_camera = intrinsics(model, model.cam(C.DETECTION_CAMERA).id)
            tracker_errors = TrackerErrors(
                KeypointErrorModel(errors.keypoints, streams[1]),
                DepthErrorModel(errors.depth.tracking, tracking_camera),
                self.extrinsic,
            )
            self.tracker = SkeletonTracker(model, spec.tracking, streams[1], errors=tracker_errors)
            self.detection = DetectionStage(
                model,
                spec.detection,
                streams[2],
                DepthErrorModel(errors.depth.detection, detection_camera),
                self.hand_eye,
            )
            self.tactile = TactilePerception(
                model, force_map=load_tactile_model(), taxel_errors=errors.tactile, rng=streams[3]
            )
        else:
            self.hand_eye = self.extrinsic = NO_OFFSET
            self.tracker = SkeletonTracker(model, spec.tracking, rng)
            self.detection = DetectionStage(model, spec.detection, rng)
            self.tactile = TactilePerception(model, force_map=load_tactile_model(realism="ideal"))
        self.wrist_home: np.ndarray | None = None
        self.last_gestures: Gestures | None = None  # the last signals' gestures (their hysteresis)
        self._seconds = {"tracking": 0.0, "tactile": 0.0}
        self.state: str | None = None  # the state of the last signals
        self.last_estimates: list[TactileEstimate] | None = None
        self._estimated_at: float | None = None  # the simulation time of ``last_estimates`` [s]

    @property
    def seconds(self) -> dict[str, float]:
        """Wall time spent in each stage of :data:`STAGES` so far [s]."""
        return self._seconds | self.detection.seconds

    @property
    def last_contacts(self):
        """The instrument's contact forces (for the trial log)."""
        return self.truth.last_contacts

    def pad_forces(self, data: mujoco.MjData):
        """The tactile estimate of both pads, for the grip-force task (at the control rate) and the signals; once
        per simulation step."""
        if self._estimated_at != data.time:
            start = time.perf_counter()
            self.last_estimates, self._estimated_at = self.tactile.estimate(data), data.time
            self._seconds["tactile"] += time.perf_counter() - start
        return self.last_estimates

    def shear_force(self, data: mujoco.MjData) -> np.ndarray:
        r""":math:`\chi_f`, the pads' shear on the object by the tactile estimate: the sum of the tangential parts of
        :math:`R_{s_p}^b f^{s_p}`, base frame (3,) [N] (the arm's force task reads it)."""
        return np.sum([estimate.tangential for estimate in self.pad_forces(data)], axis=0)

    def tracked_wrist(self) -> np.ndarray:
        return self.tracker.keypoint(f"{self.side}_wrist").copy()

    def signals(self, data: mujoco.MjData, state: str) -> dict[str, float]:
        if state != self.state:  # each state localizes afresh (no sighting from the previous approach survives)
            self.detection.reset()
        self.state = state
        out = self.truth.signals(data)
        spec = self.spec
        if active_in(spec.tracking.active, state):
            start = time.perf_counter()
            self.tracker.capture(data)
            if self.tracker.update(data) is not None and self.wrist_home is None and self.tracker.calibrated:
                wrist = self.tracked_wrist()  # NaN while no calibration frame held a plausible wrist
                self.wrist_home = wrist if np.isfinite(wrist).all() else None
            self._seconds["tracking"] += time.perf_counter() - start
        wrist = self.tracked_wrist()
        shoulder = self.tracker.keypoint(f"{self.side}_shoulder")
        home = self.wrist_home if self.wrist_home is not None else np.full(3, np.nan)
        g = self.last_gestures = gestures(spec.tracking, wrist, shoulder, home, self.last_gestures)
        out |= {
            "leader_holding_up": float(g.holding_up),
            "leader_open_palm": float(g.open_palm),
            "leader_at_home": float(g.at_home),
            "leader_wrist_x": float(wrist[0]),
            "leader_wrist_y": float(wrist[1]),
            "leader_wrist_z": float(wrist[2]),
        }
        if active_in(spec.detection.active, state):
            self.detection.step(data, focus=wrist)
        else:
            self.detection.reset()
        seen = self.detection.current
        out["object_visible"] = float(seen is not None)
        for i, c in enumerate("xyz"):
            out[f"object_{c}"] = float(seen.grasp_point[i]) if seen is not None else np.nan
            out[f"object_axis_{c}"] = float(seen.axis[i]) if seen is not None else np.nan
        if active_in(spec.tactile.active, state):
            pads = self.pad_forces(data)
            touching = [p.normal > spec.tactile.contact_force for p in pads]
            out |= {
                "contact_left": float(touching[0]),
                "contact_right": float(touching[1]),
                "grasp_established": float(all(touching)),
                "slip_ratio": slip_ratio(pads, spec.tactile.cone) if all(touching) else np.nan,
                "grip_force": float(sum(p.normal for p in pads)),
            }
        else:
            out |= {
                "contact_left": 0.0,
                "contact_right": 0.0,
                "grasp_established": 0.0,
                "slip_ratio": np.nan,
                "grip_force": 0.0,
            }
        return out

    def log_arrays(self) -> dict[str, np.ndarray]:
        """The trial log's sensing record: the calibration errors drawn (translation [m], rotation vector [rad])
        and, under ``realism: lab``, each tracking frame's true and reported keypoint pixels [px] and person scale
        [px] (docs/logs.md)."""
        out = {
            "calibration_hand_eye": self.hand_eye.as_array(),
            "calibration_tracking": self.extrinsic.as_array(),
        }
        frames = self.tracker.frames
        n = len(C.COCO18_KEYPOINTS)
        out |= {
            "keypoints_t": np.array([f.time for f in frames]),
            "keypoints_true_px": np.array([f.truth for f in frames]).reshape(-1, n, 2),
            "keypoints_measured_px": np.array([f.measured for f in frames]).reshape(-1, n, 2),
            "keypoints_scale_px": np.array([f.scale for f in frames]),
        }
        return out

    def close(self) -> None:
        self.tracker.close()
        self.detection.camera.close()
