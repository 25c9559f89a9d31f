r"""Eye-in-hand object detection (paper Section III-C): depth image -> candidate objects -> class and pose.

Stages of :meth:`ObjectDetector.detect` (their wall time accumulates in :attr:`ObjectDetector.stage_seconds`):

``cloud``
    every valid pixel deprojected (Eq. 40) and moved to the robot base frame, Eq. 11
    :math:`P_o^b = T_e^b T_c^e P_o^c` (the camera pose already composes the hand pose and the hand-eye offset), then
    cropped to the workspace box, to ``max_depth`` and optionally to a ball around a focus point; compiled
    (``_kernels.depth_cloud``: :func:`~isot_cli.perception.camera.depth_image_points` and
    :func:`~isot_cli.perception.camera.to_base` in one pass).
``filter``
    Open3D voxel down-sampling and statistical outlier removal.
``ransac``
    RANSAC plane fit (:func:`ransac_plane`); the plane is removed only when it is the table, i.e. when it holds
    at least ``plane_min_share`` of the points *and* its inliers span at least ``plane_min_size`` (no face of a
    hand-held object is that large); a cloud that spans less holds no such plane and is not fitted.
``cluster``
    Euclidean clustering (Eq. 10, DBSCAN): a point is a core point when at least ``cluster_min_points`` (MinPts)
    points lie within :math:`\xi` = ``cluster_eps``; clusters are the connected sets of core points and their
    neighbours. Clusters with fewer than ``min_cluster_points`` or more than ``max_cluster_points`` points, or
    wider than ``max_cluster_size``, are dropped.
``classify``
    shape features per cluster (:func:`cluster_features`), the SVM and the pose: centroid, PCA axis, extents, top.
    A cluster that matches one of the ``known`` detections of the last frame (:func:`match`) keeps its class and
    probability without features or SVM (the ``tracked`` method, ``docs/detection.md``).


Its shape features: :mod:`isot_cli.perception.features`; its classifier: :mod:`isot_cli.perception.classifier`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import open3d as o3d

from isot_cli.kernels import kernels
from isot_cli.perception.camera import CameraPose, Intrinsics
from isot_cli.perception.classifier import DetectorError, DetectorModel, classify
from isot_cli.perception.features import (
    FEATURE_FIELDS,
    DetectionParams,
    Shape,
    cluster_features,
    cluster_shape,
    principal_axes,
)
from isot_cli.perception.object_library import object_class

#: Clusters of the same class this close to each other are parts of one object (:func:`locate`) [m].
PART_RADIUS = 0.1
#: A cluster matches a known detection only when their bounding-box diagonals differ by at most this factor [-].
MATCH_SIZE_RATIO = 1.5


class Detection(NamedTuple):
    label: str  #: class name
    score: float  #: calibrated SVM probability of ``label`` [0, 1]
    centroid: np.ndarray  #: (3,) base frame [m], visible-surface centroid
    axis: np.ndarray  #: (3,) unit principal axis, base frame, z >= 0
    extent: np.ndarray  #: (3,) sorted PCA extents [m]
    top: np.ndarray  #: (3,) end of the cluster along +axis, on the axis line through the centroid [m]
    n_points: int  #: points of the cluster after down-sampling
    grasp: np.ndarray  #: (3,) grasp point estimate of the class (:func:`grasp_point`) [m]
    points: np.ndarray  #: (N, 3) the cluster's points, base frame [m]


def grasp_point(label: str, shape: Shape, camera: np.ndarray) -> np.ndarray:
    r"""The grasp site of class ``label`` estimated from a cluster: :math:`t - d\,a` (top ``t`` on the axis ``a``,
    the class's grasp depth ``d`` below the top) moved away from the camera by :math:`2r/\pi` perpendicular to
    the axis, the offset of the visible half-surface's centroid of a cylinder of radius ``r`` from its axis.
    Classes without a grasp site give the centroid, without the radius no radial correction."""
    cls = object_class(label)
    if cls is None or cls.grasp_depth is None:
        return shape.centroid.copy()
    point = shape.top - cls.grasp_depth * shape.axis
    if cls.radius is not None:
        away = shape.centroid - camera
        away -= (away @ shape.axis) * shape.axis
        norm = np.linalg.norm(away)
        if norm > 1e-9:
            point = point + (2.0 * cls.radius / np.pi) * away / norm
    return point


def ransac_plane(points: np.ndarray, distance: float, n: int, iterations: int, seed: int) -> np.ndarray:
    r"""Standard RANSAC plane fit, vectorized over the hypotheses: ``iterations`` planes through ``n`` random points
    each (least squares for ``n`` > 3), the one with most points within ``distance`` [m] wins and is refitted to its
    inliers. Returns the inlier mask (N,). Seeded with ``np.random.default_rng(seed)``: Open3D's
    ``segment_plane`` draws its hypotheses in parallel threads and is not reproducible even with its RNG seeded."""
    rng = np.random.default_rng(seed)
    samples = points[rng.integers(0, len(points), size=(iterations, n))]  # (I, n, 3)
    centres = samples.mean(axis=1)
    normals = np.linalg.svd(samples - centres[:, None])[2][:, -1]  # (I, 3)
    offsets = np.einsum("ij,ij->i", normals, centres)
    counts = (np.abs(points @ normals.T - offsets) <= distance).sum(axis=0)
    best = int(np.argmax(counts))
    inliers = np.abs(points @ normals[best] - offsets[best]) <= distance
    centre = points[inliers].mean(axis=0)
    normal = np.linalg.svd(points[inliers] - centre, full_matrices=False)[2][-1]
    return np.abs((points - centre) @ normal) <= distance


class Cloud(NamedTuple):
    """The processed cloud of one frame: base-frame points after plane removal and their cluster labels (-1 is
    noise)."""

    points: np.ndarray  #: (N, 3) [m]
    labels: np.ndarray  #: (N,) int


class ObjectDetector:
    """The detection pipeline with a fitted classifier; :meth:`detect` once per depth frame."""

    STAGES = ("cloud", "filter", "ransac", "cluster", "classify")

    def __init__(self, params: DetectionParams, classifier: DetectorModel | None):
        if classifier is not None:
            ours = params.model_dump()
            mismatch = [
                f"{k}={ours[k]} (dataset: {classifier.feature_params[k]})"
                for k in FEATURE_FIELDS
                if k in classifier.feature_params and not np.isclose(ours[k], classifier.feature_params[k])
            ]
            if mismatch:
                raise DetectorError(
                    "detection parameters differ from the detector dataset's: "
                    + ", ".join(mismatch)
                    + "; retrain with `isot train detector`"
                )
        self.params = params
        self.classifier = classifier
        self._box = np.concatenate([params.crop_min, params.crop_max]).astype(float)  # the workspace crop [m]
        self.stage_seconds = dict.fromkeys(self.STAGES, 0.0)  #: accumulated wall time per stage [s]
        self.frames = 0  #: frames processed

    def _lap(self, stage: str, start: float) -> float:
        now = time.perf_counter()
        self.stage_seconds[stage] += now - start
        return now

    def segment(
        self,
        depth: np.ndarray,
        k: Intrinsics,
        pose: CameraPose,
        focus: np.ndarray | None = None,
        radius: float | None = None,
    ) -> Cloud:
        """Stages ``cloud`` to ``cluster``: the processed base-frame cloud and its DBSCAN labels. With ``focus``
        (3,) [m] only points within ``radius`` (default ``focus_radius``) [m] of it are kept."""
        return self.separate(self.filtered(depth, k, pose, focus, radius))

    def filtered(
        self,
        depth: np.ndarray,
        k: Intrinsics,
        pose: CameraPose,
        focus: np.ndarray | None = None,
        radius: float | None = None,
    ) -> o3d.geometry.PointCloud:
        """Stages ``cloud`` and ``filter``: the base-frame cloud in the workspace crop (and the focus ball of
        ``radius``, default ``focus_radius`` [m]), on the voxel grid, without its statistical outliers."""
        p = self.params
        self.frames += 1
        start = time.perf_counter()
        camera = np.concatenate([[k.fx, k.fy, k.cx, k.cy, p.max_depth], pose.rotation.ravel(), pose.translation])
        ball = None if focus is None else np.append(focus, p.focus_radius if radius is None else radius)
        points = np.empty((depth.size, 3))
        count = kernels.depth_cloud(np.ascontiguousarray(depth, dtype=np.float32), camera, self._box, ball, points)
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points[:count]))
        start = self._lap("cloud", start)
        cloud = cloud.voxel_down_sample(p.voxel_size)
        if len(cloud.points) > p.outlier_neighbors:
            cloud, _ = cloud.remove_statistical_outlier(p.outlier_neighbors, p.outlier_std_ratio)
        self._lap("filter", start)
        return cloud

    def separate(self, cloud: o3d.geometry.PointCloud) -> Cloud:
        """Stages ``ransac`` and ``cluster`` on a :meth:`filtered` cloud: the table plane removed (when it is one)
        and the DBSCAN labels of what is left."""
        p = self.params
        start = time.perf_counter()
        points = np.asarray(cloud.points)
        # a cloud smaller than plane_min_size holds no table (the inliers' span is at most the cloud's): no RANSAC
        if len(points) >= max(p.ransac_n, 10) and np.linalg.norm(np.ptp(points, axis=0)) >= p.plane_min_size:
            inliers = ransac_plane(points, p.plane_distance, p.ransac_n, p.ransac_iterations, p.seed)
            if (
                inliers.sum() >= p.plane_min_share * len(points)
                and np.linalg.norm(np.ptp(points[inliers], axis=0)) >= p.plane_min_size
            ):
                cloud = cloud.select_by_index(np.flatnonzero(inliers).tolist(), invert=True)
                points = np.asarray(cloud.points)
        start = self._lap("ransac", start)
        labels = (
            np.asarray(cloud.cluster_dbscan(p.cluster_eps, p.cluster_min_points))
            if len(points)
            else np.zeros(0, dtype=int)
        )
        self._lap("cluster", start)
        return Cloud(points, labels)

    def clusters(self, cloud: Cloud) -> list[np.ndarray]:
        """The clusters' points within the size bounds, largest first."""
        p = self.params
        ids, counts = np.unique(cloud.labels[cloud.labels >= 0], return_counts=True)
        keep = [(c, i) for i, c in zip(ids, counts) if p.min_cluster_points <= c <= p.max_cluster_points]
        clusters = [cloud.points[cloud.labels == i] for _, i in sorted(keep, key=lambda t: (-t[0], t[1]))]
        return [c for c in clusters if np.linalg.norm(np.ptp(c, axis=0)) <= p.max_cluster_size]

    def detect(
        self,
        depth: np.ndarray,
        k: Intrinsics,
        pose: CameraPose,
        focus: np.ndarray | None = None,
        radius: float | None = None,
        known: Sequence[Detection] = (),
        gate: float = 0.0,
    ) -> list[Detection]:
        """Every candidate object of a depth image (H, W) [m], classified, with its pose in the base frame; most
        probable first. ``focus`` (3,) [m], e.g. the tracked hand of the partner, restricts the search to a ball
        of ``radius`` (default ``focus_radius``) [m] around it (fewer clusters: faster, fewer false candidates).
        A cluster that :func:`match` es one of ``known`` (the last frame's detections) within ``gate`` [m] takes
        its class and probability; only the others are classified."""
        if self.classifier is None:
            raise DetectorError("ObjectDetector.detect needs a classifier (load_classifier())")
        clusters = self.clusters(self.segment(depth, k, pose, focus, radius))
        start = time.perf_counter()
        detections = []
        if clusters:
            camera = pose.translation
            axes = [principal_axes(c) for c in clusters]
            shapes = [cluster_shape(c, a) for c, a in zip(clusters, axes)]
            matched = [match(shape, known, gate) for shape in shapes]
            new = [i for i, m in enumerate(matched) if m is None]
            labels: list[tuple[str, float] | None] = [None if m is None else (m.label, m.score) for m in matched]
            if new:
                features = np.array([cluster_features(clusters[i], k, pose, self.params, axes[i]) for i in new])
                indices, scores = classify(self.classifier.probabilities, features)
                for i, index, score in zip(new, indices, scores):
                    labels[i] = (self.classifier.class_names[int(index)], float(score))
            for points, shape, classified in zip(clusters, shapes, labels):
                assert classified is not None, "every cluster is matched or classified"
                label, score = classified
                detections.append(
                    Detection(
                        label,
                        score,
                        shape.centroid,
                        shape.axis,
                        shape.extent,
                        shape.top,
                        len(points),
                        grasp_point(label, shape, camera),
                        points,
                    )
                )
            detections.sort(key=lambda d: -d.score)
        self._lap("classify", start)
        return detections


def match(shape: Shape, known: Sequence[Detection], gate: float) -> Detection | None:
    """The known detection nearest ``shape`` by centroid, if it lies within ``gate`` [m] and the two bounding-box
    diagonals (of the PCA extents) differ by at most :data:`MATCH_SIZE_RATIO`: the same object seen one frame
    later. None otherwise (and always without ``known``)."""
    if not known:
        return None
    distances = [float(np.linalg.norm(d.centroid - shape.centroid)) for d in known]
    nearest = int(np.argmin(distances))
    size, known_size = np.linalg.norm(shape.extent), np.linalg.norm(known[nearest].extent)
    if distances[nearest] > gate or max(size, known_size) > MATCH_SIZE_RATIO * min(size, known_size):
        return None
    return known[nearest]


def locate(
    detections: list[Detection], label: str, min_score: float = 0.0, part_radius: float = PART_RADIUS
) -> Detection | None:
    """The detection of class ``label`` to grasp, or None: the most probable one with at least ``min_score``, or,
    when the object fell apart into several clusters of that class (a hand or the nut's rim hides a band of it),
    the part with the highest top among those whose centroids lie within ``part_radius`` [m] of the most probable:
    the grasp sites are defined from the object's top."""
    wanted = [d for d in detections if d.label == label and d.score >= min_score]
    if not wanted:
        return None
    best = max(wanted, key=lambda d: d.score)
    parts = [d for d in wanted if np.linalg.norm(d.centroid - best.centroid) <= part_radius]
    return max(parts, key=lambda d: d.top[2])


def object_axis(
    detections: list[Detection],
    chosen: Detection,
    prior: npt.ArrayLike,
    face_angle: float = 20.0,
    part_radius: float = PART_RADIUS,
    normal_radius: float = 0.008,
    iterations: int = 5,
) -> np.ndarray | None:
    r"""The axis (unit, z >= 0) of an axisymmetric object from the surface normals of the union of the parts of
    ``chosen``'s class within ``part_radius`` [m] of it (the cap and the barrel of a marker; the nut, the bolt's
    shank and its end): the normals of its end faces are parallel to the axis, those of its sides orthogonal, so

    .. math:: a = rg\max_{\|a\| = 1}\ \sum_{	ext{end}} (n \cdot a)^2 - \sum_{	ext{side}} (n \cdot a)^2,

    the top eigenvector of :math:`\sum_{	ext{end}} n n^T - \sum_{	ext{side}} n n^T`. A normal is an end face's
    when it is within ``face_angle`` [deg] of the current axis and a side's when it is within ``face_angle`` of
    orthogonal; the iteration starts at ``prior`` (the object held up: near vertical) and re-sorts the normals at
    each step. Unlike the principal axis of the points, which leans towards a short cylinder's visible end face,
    this uses every visible surface. None with fewer than 10 usable normals."""
    points = np.concatenate(
        [
            d.points
            for d in detections
            if d.label == chosen.label and np.linalg.norm(d.centroid - chosen.centroid) <= part_radius
        ]
    )
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=normal_radius, max_nn=20))
    normals = np.asarray(cloud.normals)
    end_cos, side_sin = np.cos(np.radians(face_angle)), np.sin(np.radians(face_angle))
    axis = np.asarray(prior, dtype=float) / np.linalg.norm(prior)
    for _ in range(iterations):
        alignment = np.abs(normals @ axis)
        end, side = normals[alignment > end_cos], normals[alignment < side_sin]
        if len(end) + len(side) < 10:
            return None
        refined = np.linalg.eigh(end.T @ end - side.T @ side)[1][:, -1]
        refined *= np.sign(refined @ axis)
        converged = refined @ axis > np.cos(np.radians(0.01))
        axis = refined
        if converged:
            break
    return axis if axis[2] >= 0 else -axis


def axis_top(points: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The end of a cluster along +``axis`` on the axis line through its centroid [m] (``Shape.top`` for another
    axis)."""
    centroid = points.mean(axis=0)
    return centroid + float(((points - centroid) @ axis).max()) * axis
