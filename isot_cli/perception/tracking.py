r"""Skeleton tracking with the fixed tracking camera (paper III-B), at its own rate and latency.

Per frame, for each of the 18 COCO keypoints of the leader:

1. the pixel :math:`(I_x, I_y)` is MuJoCo's ``camprojection`` sensor of the keypoint site (periodic at
   ``1 / rate`` and delayed by the processing latency), plus pixel noise;
2. the depth :math:`p_d` is the tracking camera's depth *at the capture time* around that pixel (median of a
   small window, of its depths near the keypoint's predicted depth once it has an estimate), ray-cast through
   those pixels only (:meth:`~isot_cli.perception.camera.DepthCamera.depth_at`: the rendered depth image's values
   at the pixels the tracker reads) - an occluded keypoint gets the occluder's depth, as with a real depth camera -
   plus depth noise and the limb radius (a joint centre lies behind the visible surface);
3. Eq. 40 deprojects it into the camera frame and Eq. 41 maps it to the robot base frame;
4. the paper's band-pass: a keypoint is accepted only when its depth lies in ``depth_band`` and its bone to the
   parent keypoint (the parent's measurement in this frame or its estimate) is within ``bone_tolerance`` of the
   length calibrated on the first ``calibration_frames`` frames (their median; this rejects occluded keypoints,
   whose depth is the occluder's). A keypoint whose parent was not measured in this frame is rejected only when it
   lies in front of its own estimate (an occluder): the parent's estimate may be stale. A left/right pair of limb
   keypoints measured at one place is a 2-D detector's inversion and neither is used
   (:meth:`~SkeletonTracker.duplicates`; in the calibration frames also :func:`wrong_side`). Rejected keypoints
   hold their last estimate;
5. an accepted keypoint passes the median of its last ``median_frames`` measurements and a One Euro filter
   (``cutoff``, ``speed_gain``, ``speed_cutoff``): what a 2-D detector's jitter, misses and left/right inversions
   need (docs/sensing.md).

A temporal band-pass on positions would remove the static pose the follower needs, so the band is applied in depth
(the paper's "region of uncertainty based on the threshold imposed by :math:`p_d`") and the temporal part is the
low-pass (docs/perception.md).
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.config.experiment import TrackingSpec
from isot_cli.models.scene import keypoint_sensor
from isot_cli.perception.camera import CameraPose, DepthCamera, deproject, project, to_base, to_camera
from isot_cli.perception.sensor_errors.calibration import PoseOffset
from isot_cli.perception.sensor_errors.depth import DepthErrorModel
from isot_cli.perception.sensor_errors.keypoints import KeypointErrorModel

#: Parent of each keypoint in the COCO-18 skeleton (the neck is the root).
PARENT = {
    "nose": "neck",
    "r_shoulder": "neck",
    "r_elbow": "r_shoulder",
    "r_wrist": "r_elbow",
    "l_shoulder": "neck",
    "l_elbow": "l_shoulder",
    "l_wrist": "l_elbow",
    "r_hip": "neck",
    "r_knee": "r_hip",
    "r_ankle": "r_knee",
    "l_hip": "neck",
    "l_knee": "l_hip",
    "l_ankle": "l_knee",
    "r_eye": "nose",
    "l_eye": "nose",
    "r_ear": "r_eye",
    "l_ear": "l_eye",
}
_INDEX = {name: i for i, name in enumerate(C.COCO18_KEYPOINTS)}
#: The left/right pairs of limb keypoints (indices), at least a hip width apart in the standing pose; the eyes and
#: ears are close by anatomy and not checked.
LIMB_PAIRS = tuple(
    (_INDEX["l_" + joint], _INDEX["r_" + joint]) for joint in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle")
)
_SHOULDERS, _HIPS = LIMB_PAIRS[0], LIMB_PAIRS[3]


def _alpha(cutoff: float, period: float) -> float:
    """The smoothing factor of a first-order low-pass at ``cutoff`` [Hz] sampled every ``period`` [s]."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff * period)


class SkeletonFrame(NamedTuple):
    """One processed tracking frame."""

    capture_time: float  #: when the image was taken [s]
    measured: np.ndarray  #: (18, 3) deprojected keypoints, base frame, NaN where missing [m]
    accepted: np.ndarray  #: (18,) bool: passed the depth band and the bone check, or re-acquired
    occluded: np.ndarray  #: (18,) bool: rejected because the depth is the occluder's (bone check)
    duplicate: np.ndarray  #: (18,) bool: rejected as one of a left/right pair reported at one place (an inversion)
    reacquired: np.ndarray  #: (18,) bool: accepted again after ``reacquire_frames`` rejections that agree


class Capture(NamedTuple):
    """What the camera saw at a frame instant, waiting for its delayed keypoint pixels."""

    pose: CameraPose  #: the camera's pose as calibrated (the true one under ``realism: ideal``)
    pixel_noise: np.ndarray  #: (18, 2) the detector's displacement of each keypoint [px]
    windows: np.ndarray  #: (18, w) the depths of each keypoint's pixel window, NaN outside the image [m]


class TrackerErrors(NamedTuple):
    """The tracking chain's error models under ``realism: lab`` (:mod:`isot_cli.perception.sensor_errors`)."""

    keypoints: KeypointErrorModel  #: the 2-D detector's errors (in place of ``pixel_noise``)
    depth: DepthErrorModel  #: the depth camera's (in place of ``depth_noise``)
    extrinsic: PoseOffset  #: the camera's calibration error


class KeypointFrame(NamedTuple):
    """One frame's true and reported keypoint pixels (the trial log's ``keypoints_*``)."""

    time: float  #: capture time [s]
    truth: np.ndarray  #: (18, 2) [px]
    measured: np.ndarray  #: (18, 2) [px]
    scale: float  #: the person's scale s [px]


def wrong_side(measured: np.ndarray, duplicate: np.ndarray) -> np.ndarray:
    """(18,) bool: in the calibration pose (the leader faces the camera, arms at the sides), the limb keypoints
    measured on the other side of the body's midplane than they belong to. The midplane is normal to the line
    joining the shoulders, through their midpoint; the hips' when a shoulder is not measured or is a duplicate.
    A persistent left/right inversion whose counterpart is not measured escapes
    :meth:`SkeletonTracker.duplicates`, not this. No test without either pair."""
    wrong = np.zeros(len(measured), dtype=bool)
    for reference in (_SHOULDERS, _HIPS):
        pair = list(reference)
        left, right = measured[pair]
        across = left - right
        width = float(np.linalg.norm(across))
        if duplicate[pair].any() or not np.isfinite(width) or width == 0.0:
            continue
        side = (measured - 0.5 * (left + right)) @ (across / width)  # > 0: the left side
        for i, j in LIMB_PAIRS:
            if (i, j) != reference:
                wrong[i], wrong[j] = bool(side[i] < 0.0), bool(side[j] > 0.0)
        return wrong
    return wrong


class SkeletonTracker:
    """Tracks the leader's keypoints; ``keypoints`` holds the filtered estimates (base frame [m])."""

    def __init__(
        self,
        model: mujoco.MjModel,
        spec: TrackingSpec,
        rng: np.random.Generator,
        prefix: str = C.LEADER,
        errors: TrackerErrors | None = None,
    ):
        """``errors``: the lab error models (None: ``realism: ideal``, Gaussian ``pixel_noise`` and
        ``depth_noise``)."""
        self.model, self.spec, self.rng, self.errors = model, spec, rng, errors
        self.frames: list[KeypointFrame] = []
        self.camera = DepthCamera(model, C.TRACKING_CAMERA)
        self.sensor_adr = np.array(
            [model.sensor_adr[model.sensor(keypoint_sensor(prefix, k)).id] for k in C.COCO18_KEYPOINTS]
        )
        self.sites = np.array([model.site(prefix + k).id for k in C.COCO18_KEYPOINTS])
        w = spec.depth_window
        du, dv = np.meshgrid(np.arange(-w, w + 1), np.arange(-w, w + 1))
        self._window = np.column_stack([du.ravel(), dv.ravel()])  # (25, 2) offsets of a window [px]
        self.period = 1.0 / spec.rate
        self.timestep = model.opt.timestep
        self.captures: dict[int, Capture] = {}  # capture index -> what the camera saw
        self.processed = -1
        self.keypoints = np.full((len(C.COCO18_KEYPOINTS), 3), np.nan)
        self.bones: np.ndarray | None = None
        self._calibration: list[np.ndarray] = []  # the calibration frames' bone lengths
        self._calibration_points: list[np.ndarray] = []  # the calibration frames' accepted measurements (NaN: not)
        self.history: list[list[np.ndarray]] = [[] for _ in C.COCO18_KEYPOINTS]  # accepted measurements, per keypoint
        #: per keypoint, the (measurement, bone length) of the frames the bone check has rejected since it last passed
        self.rejected: list[list[tuple[np.ndarray, float]]] = [[] for _ in C.COCO18_KEYPOINTS]
        self.last_frame: SkeletonFrame | None = None
        self.speeds = np.zeros((len(C.COCO18_KEYPOINTS), 3))  # the One Euro filter's low-passed speeds [m/s]

    def _index(self, t: float) -> int:
        return int(math.floor(t / self.period + 1e-6))

    def capture(self, data: mujoco.MjData) -> bool:
        """Take the depth around each keypoint when a frame is due (the camprojection sensors sample at the same
        instants): the keypoints' pixels now (the value the sensors will report after the delay) plus this frame's
        pixel noise, and the median depth of the window around each."""
        k = self._index(data.time)
        if k in self.captures or abs(data.time - k * self.period) > 0.5 * self.timestep:
            return False
        intr, pose = self.camera.intrinsics, self.camera.pose(data)
        truth = project(intr, to_camera(pose, data.site_xpos[self.sites]))
        if self.errors is None:
            noise = self.rng.normal(0.0, self.spec.pixel_noise, (len(self.sites), 2))
        else:
            reading = self.errors.keypoints.read(truth)
            noise = reading.pixels - truth
            self.frames.append(KeypointFrame(k * self.period, truth, reading.pixels, reading.scale))
        corner = np.floor(truth + noise).astype(int)
        pixels = corner[:, None, :] + self._window[None]  # (18, 25, 2)
        inside = (
            (pixels[..., 0] >= 0)
            & (pixels[..., 0] < intr.width)
            & (pixels[..., 1] >= 0)
            & (pixels[..., 1] < intr.height)
        )
        window = np.full(inside.shape, np.nan)
        window[inside] = self.camera.depth_at(data, pixels[inside][:, 0], pixels[inside][:, 1])
        if self.errors is not None:
            window[inside] = self.errors.depth.values(window[inside], self.rng)
        centre = (corner[:, 0] >= 0) & (corner[:, 0] < intr.width) & (corner[:, 1] >= 0) & (corner[:, 1] < intr.height)
        window[~centre] = np.nan
        self.captures[k] = Capture(pose if self.errors is None else self.errors.extrinsic.apply(pose), noise, window)
        return True

    def update(self, data: mujoco.MjData) -> SkeletonFrame | None:
        """Process the frame whose delayed pixels have just become readable (``delay`` plus one step after its
        capture: MuJoCo reads a delayed sensor before writing the step's sample)."""
        k = self._index(data.time - self.spec.delay - self.timestep)
        if k <= self.processed or k not in self.captures:
            return None
        self.processed = k
        seen = self.captures.pop(k)
        for old in [i for i in self.captures if i < k]:
            del self.captures[old]
        pixels = np.column_stack([data.sensordata[self.sensor_adr], data.sensordata[self.sensor_adr + 1]])
        calibrated = self.calibrated
        frame = self.measure(k * self.period, pixels + seen.pixel_noise, seen.windows, seen.pose)
        if not calibrated:
            self._calibration_points.append(np.where(frame.accepted[:, None], frame.measured, np.nan))
        self._filter(frame)
        if self.calibrated and not calibrated:  # the median of every calibration frame's accepted measurement
            with warnings.catch_warnings():  # a keypoint never accepted keeps no estimate
                warnings.simplefilter("ignore", RuntimeWarning)
                median = np.nanmedian(self._calibration_points, axis=0)
            for i in np.flatnonzero(np.isfinite(median[:, 0])):
                self.keypoints[i], self.history[i] = median[i], [median[i]]
            self._calibration_points.clear()
        self.last_frame = frame
        return frame

    def estimate_depths(self, pose: CameraPose) -> np.ndarray:
        """Each keypoint's current estimate's depth in the camera at ``pose`` (18,) [m] (meaningless where it has
        none yet)."""
        return to_camera(pose, np.nan_to_num(self.keypoints, nan=0.0))[:, 2]

    def window_depth(self, windows: np.ndarray, estimated: np.ndarray) -> np.ndarray:
        """Each keypoint's depth [m] from its pixel window (18, w): the median of the window's depths within
        ``depth_gate`` of the depth its estimate predicts (``estimated``, :meth:`estimate_depths`: the visible
        surface lies ``surface_offset`` in front of it); the whole window's median before the first estimate or
        when none is near."""
        with warnings.catch_warnings():  # a window wholly outside the image stays NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            depth = np.nanmedian(windows, axis=1)
            predicted = estimated - self.spec.surface_offset
            near = np.isfinite(self.keypoints[:, 0])[:, None] & (
                np.abs(windows - predicted[:, None]) <= self.spec.depth_gate
            )
            gated = np.where(near, windows, np.nan)
            has = near.any(axis=1)
            depth[has] = np.nanmedian(gated[has], axis=1)
        return depth

    def measure(self, capture_time: float, pixels: np.ndarray, windows: np.ndarray, pose) -> SkeletonFrame:
        """Eq. 40 and 41 for every keypoint from its (noisy) pixel [px] and its window's depth
        (:meth:`window_depth`) [m], with depth noise, the limb radius, the depth band and the bone check."""
        estimated = self.estimate_depths(pose)
        depth = self.window_depth(windows, estimated)
        spec, k = self.spec, self.camera.intrinsics
        noise = self.rng.normal(0.0, spec.depth_noise, depth.shape) if self.errors is None else 0.0
        p_d = depth + noise + spec.surface_offset
        in_band = np.isfinite(p_d) & (p_d > spec.depth_band[0]) & (p_d < spec.depth_band[1])
        measured = np.full((len(p_d), 3), np.nan)
        measured[in_band] = to_base(pose, deproject(k, pixels[in_band], p_d[in_band]))
        duplicate = self.duplicates(measured)
        occluded = np.zeros(len(p_d), dtype=bool)
        reacquired = np.zeros(len(p_d), dtype=bool)
        if self.bones is None and in_band.any():  # calibration: the first frames (the leader stands at home)
            duplicate |= wrong_side(measured, duplicate)
            lengths = self._bone_lengths(np.where(duplicate[:, None], np.nan, measured))
            implausible = lengths > spec.max_bone  # no human bone: a detector's miss, not this keypoint
            occluded |= implausible
            self._calibration.append(np.where(implausible, np.nan, lengths))
            if len(self._calibration) >= spec.calibration_frames:
                with warnings.catch_warnings():  # a bone never measured stays NaN (unchecked)
                    warnings.simplefilter("ignore", RuntimeWarning)
                    self.bones = np.nanmedian(self._calibration, axis=0)
        if self.bones is not None:
            for name, parent in PARENT.items():
                i, j = _INDEX[name], _INDEX[parent]
                if duplicate[i]:
                    continue
                fresh = bool(in_band[j] and not (occluded[j] or duplicate[j]))  # the parent was measured now
                references = [measured[j], self.keypoints[j]] if fresh else [self.keypoints[j]]
                spans = [float(np.linalg.norm(measured[i] - reference)) for reference in references]
                tolerance = spec.bone_tolerance * self.bones[i]
                fits = any(abs(span - self.bones[i]) <= tolerance for span in spans)
                in_front = bool(p_d[i] < estimated[i] - spec.depth_gate)
                if in_band[i] and np.isfinite(self.bones[i]) and not fits and (fresh or in_front):
                    occluded[i] = True
                    reacquired[i] = self._reacquire(i, j, measured[i], spans[0], in_front)
                else:
                    self.rejected[i].clear()
        occluded &= ~reacquired
        return SkeletonFrame(capture_time, measured, in_band & ~occluded & ~duplicate, occluded, duplicate, reacquired)

    def duplicates(self, measured: np.ndarray) -> np.ndarray:
        """(18,) bool: the limb keypoints (:data:`LIMB_PAIRS`) measured within ``duplicate_radius`` of their left/right
        counterpart. A 2-D detector's left/right inversion reports a keypoint at its counterpart's place, so one of
        the two is wrong and which one is unknown: neither is used this frame (both hold their estimates)."""
        duplicate = np.zeros(len(measured), dtype=bool)
        if self.spec.duplicate_radius == 0.0:
            return duplicate
        for left, right in LIMB_PAIRS:
            gap = measured[left] - measured[right]
            if np.isfinite(gap).all() and float(np.linalg.norm(gap)) < self.spec.duplicate_radius:
                duplicate[[left, right]] = True
        return duplicate

    def _reacquire(self, i: int, parent: int, measured: np.ndarray, length: float, in_front: bool) -> bool:
        r"""Keypoint ``i``, just rejected by the bone check (``measured`` at ``length`` from ``parent``), is
        re-acquired when its last ``reacquire_frames`` measurements were all rejected and agree, all within
        ``reacquire_radius`` of their median: a steady keypoint whose bone or parent is wrong (a parent's detector
        error that persists), or whose estimate was lost to one. The count restarts on an occluder's measurement
        (``in_front``: more than ``depth_gate`` in front of an estimate that still fits its parent) and on a length
        no bone has (``max_bone``). The bone is re-calibrated to the median of those frames' lengths."""
        spec, bones = self.spec, self.bones
        assert bones is not None, "the bone check runs once calibrated"
        held = float(np.linalg.norm(self.keypoints[i] - self.keypoints[parent]))
        occluder = in_front and abs(held - bones[i]) <= spec.bone_tolerance * bones[i]
        frames = spec.reacquire_frames
        if frames == 0 or occluder or length > spec.max_bone:
            self.rejected[i].clear()
            return False
        rejected = self.rejected[i] = (self.rejected[i] + [(measured, length)])[-frames:]
        if len(rejected) < frames:
            return False
        points = np.array([m for m, _ in rejected])
        centre = np.median(points, axis=0)
        if float(np.linalg.norm(points - centre, axis=1).max()) > spec.reacquire_radius:
            return False
        bones[i] = float(np.median([b for _, b in rejected]))
        self.history[i] = list(points[-spec.median_frames :])
        self.keypoints[i] = np.median(self.history[i], axis=0)
        rejected.clear()
        return True

    @property
    def calibrated(self) -> bool:
        """The bone lengths are calibrated (after ``calibration_frames`` frames)."""
        return self.bones is not None

    def _bone_lengths(self, points: np.ndarray) -> np.ndarray:
        """Bone length to the parent per keypoint; NaN where either end was not measured [m]."""
        lengths = np.full(len(points), np.nan)
        for name, parent in PARENT.items():
            lengths[_INDEX[name]] = np.linalg.norm(points[_INDEX[name]] - points[_INDEX[parent]])
        return lengths

    def _filter(self, frame: SkeletonFrame) -> None:
        r"""Per accepted keypoint: the median of its last ``median_frames`` accepted measurements (an isolated
        outlier of the 2-D detector does not pass), then the One Euro filter: a first-order low-pass whose cutoff is
        ``cutoff + speed_gain |v|``, :math:`v` the keypoint's speed low-passed at ``speed_cutoff`` (smooth at rest,
        little lag in a fast gesture)."""
        spec = self.spec
        for i in np.flatnonzero(frame.accepted & ~frame.reacquired):  # a re-acquired one restarts at its median
            m = frame.measured[i]
            if np.isnan(self.keypoints[i, 0]):
                self.keypoints[i], self.history[i] = m, [m]
                continue
            self.history[i] = (self.history[i] + [m])[-spec.median_frames :]
            target = np.median(self.history[i], axis=0)
            # the One Euro filter (Casiez et al. 2012): its cutoff rises with the low-passed speed
            speed = (target - self.keypoints[i]) / self.period
            self.speeds[i] += _alpha(spec.speed_cutoff, self.period) * (speed - self.speeds[i])
            cutoff = spec.cutoff + spec.speed_gain * float(np.linalg.norm(self.speeds[i]))
            self.keypoints[i] += _alpha(cutoff, self.period) * (target - self.keypoints[i])

    def keypoint(self, name: str) -> np.ndarray:
        """The filtered estimate of keypoint ``name`` (NaN until first seen) [m]."""
        return self.keypoints[_INDEX[name]]

    def close(self) -> None:
        self.camera.close()


class Gestures(NamedTuple):
    """The posture signals of Algorithm 1, from the filtered keypoints of the active arm."""

    holding_up: bool
    open_palm: bool
    at_home: bool


def gestures(
    spec: TrackingSpec,
    wrist: np.ndarray,
    shoulder: np.ndarray,
    wrist_home: np.ndarray,
    previous: Gestures | None = None,
) -> Gestures:
    """Holding the object up: the wrist raised ``hold_rise`` above its home but below the open-palm height, and not
    at home. Open palm: the wrist higher than ``palm_above_shoulder`` above the shoulder. At home: the wrist within
    ``home_radius`` (a wrist at home holds nothing up). A gesture already seen (``previous``) holds until its
    margin is passed by ``hysteresis`` the other way, so that estimate noise near a threshold does not make it
    flicker."""
    if np.isnan(wrist).any() or np.isnan(wrist_home).any():
        return Gestures(False, False, False)
    was = previous or Gestures(False, False, False)
    h = spec.hysteresis
    palm = (
        bool(wrist[2] > shoulder[2] + spec.palm_above_shoulder - (h if was.open_palm else 0.0))
        if not np.isnan(shoulder).any()
        else False
    )
    raised = bool(wrist[2] > wrist_home[2] + spec.hold_rise - (h if was.holding_up else 0.0))
    home = bool(np.linalg.norm(wrist - wrist_home) < spec.home_radius + (h if was.at_home else 0.0))
    return Gestures(raised and not palm and not home, palm, home)
