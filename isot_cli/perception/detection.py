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
    hand-held object is that large).
``cluster``
    Euclidean clustering (Eq. 10, DBSCAN): a point is a core point when at least ``cluster_min_points`` (MinPts)
    points lie within :math:`\xi` = ``cluster_eps``; clusters are the connected sets of core points and their
    neighbours. Clusters with fewer than ``min_cluster_points`` or more than ``max_cluster_points`` points, or
    wider than ``max_cluster_size``, are dropped.
``classify``
    shape features per cluster (:func:`cluster_features`), the SVM and the pose: centroid, PCA axis, extents, top.

Shape features (78, all in metres or dimensionless, independent of the viewing distance):

* ``0-2``  extents of the cluster along its PCA axes, sorted :math:`e_1 \ge e_2 \ge e_3` [m];
* ``3-5``  square roots of the covariance eigenvalues :math:`\sqrt{\lambda_1} \ge \sqrt{\lambda_2} \ge
  \sqrt{\lambda_3}` [m];
* ``6-7``  :math:`e_2/e_1`, :math:`e_3/e_1`;
* ``8-10`` linearity :math:`(\lambda_1-\lambda_2)/\lambda_1`, planarity :math:`(\lambda_2-\lambda_3)/\lambda_1`,
  sphericity :math:`\lambda_3/\lambda_1`;
* ``11``   square root of the visible area, :math:`\sqrt{n\,\max(v, z/f)^2}` [m] (``n`` points of voxel ``v`` seen
  at depth ``z`` with focal length ``f``);
* ``12``   depth span of the cluster along the viewing direction [m];
* ``13-23`` D2 shape distribution: histogram of the distances between point pairs, 11 bins on [0, 0.33] m;
* ``24-56`` mean FPFH descriptor (33 bins, normals of radius ``normal_radius`` oriented to the camera, features of
  radius ``fpfh_radius``; clusters above :data:`FPFH_POINTS` points strided down to that size for speed), each of
  its three 11-bin parts summing to 1;
* ``57-68`` for each PCA axis :math:`u_i`, the histogram (4 bins on [0, 1], shares) of :math:`|n \cdot u_i|` over
  the FPFH normals: flat faces, cylinders and spheres differ;
* ``69-74`` width profile: the largest distance of the points from the principal axis in 6 equal slices along it
  [m], the wider end first (a bottle's neck, a hammer's head, the nut on the bolt);
* ``75-76`` radius and RMS residual of a circle fitted (Kasa) to the points projected across the principal axis
  [m], clipped at 0.2 m: the radius of a cylindrical part;
* ``77``   share of the points within 2 px of the image border: the extents of a cut object are lower bounds.

The SVM (RBF kernel on standardized features) is fitted by ``isot train detector`` on the dataset it renders
(``isot_cli/perception/data/detector_dataset.npz``) and shipped as plain arrays (``detector_model.npz``), read
at run time without scikit-learn.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import open3d as o3d
from scipy.spatial.distance import pdist

from isot_cli.config.experiment import DetectorSettings
from isot_cli.errors import IsotError
from isot_cli.kernels import kernels
from isot_cli.perception import store
from isot_cli.perception.camera import CameraPose, Intrinsics, project, to_camera
from isot_cli.perception.object_library import object_class

#: D2 histogram bin edges [m].
D2_EDGES = np.linspace(0.0, 0.33, 12)
#: Point pairs of the D2 histogram are drawn from at most this many points (evenly strided, deterministic).
D2_POINTS = 160
#: Normals and FPFH are computed on at most about this many points of a cluster (evenly strided, deterministic):
#: FPFH dominates the cost of the features.
FPFH_POINTS = 300
#: Bin edges of the normal-to-axis alignment histograms, :math:`|n \cdot u_i|`.
NORMAL_EDGES = np.linspace(0.0, 1.0 + 1e-9, 5)
#: Bins of the width profile along the principal axis.
PROFILE_BINS = 6
#: Clusters of the same class this close to each other are parts of one object (:func:`locate`) [m].
PART_RADIUS = 0.1
#: Pixels this close to the image border count as on the border [px].
BORDER = 2.0
#: Circle-fit radius and residual are clipped here [m] (a straight section fits a huge circle).
MAX_RADIUS = 0.2
N_FEATURES = 3 + 3 + 2 + 3 + 1 + 1 + (len(D2_EDGES) - 1) + 33 + 3 * (len(NORMAL_EDGES) - 1) + PROFILE_BINS + 3


class DetectorError(IsotError):
    """The detector cannot run (no dataset, or a dataset built with other feature parameters)."""


#: The pipeline's parameters: the ``detection`` section of a task file without its scheduling keys.
DetectionParams = DetectorSettings


#: Fields that change the features: the runtime values must equal those the dataset was built with.
FEATURE_FIELDS = (
    "voxel_size",
    "outlier_neighbors",
    "outlier_std_ratio",
    "cluster_eps",
    "cluster_min_points",
    "normal_radius",
    "fpfh_radius",
)


class Shape(NamedTuple):
    """Pose and size of a point cluster in the base frame."""

    centroid: np.ndarray  #: (3,) mean of the points [m]
    axis: np.ndarray  #: (3,) unit principal axis (PCA), z >= 0
    extent: np.ndarray  #: (3,) extents along the PCA axes, descending [m]
    top: np.ndarray  #: (3,) centroid + (largest projection on +axis) * axis [m]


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


class SVMProbabilities:
    r"""The fitted detector's class probabilities (standardization, RBF SVC with one-vs-one decisions,
    scikit-learn's one-vs-rest tie-breaking transform, a Platt sigmoid per class, normalization) evaluated with numpy
    from plain arrays: scikit-learn's ``predict_proba`` to round-off (tests), without its per-call validation and
    dispatch, which cost more than the arithmetic for a few clusters, and without scikit-learn at run time.
    ``isot train detector`` fits the model and writes these arrays
    (:func:`~isot_cli.perception.detection_training.evaluation`); :func:`load_classifier` reads them.

    One-vs-one decision of classes :math:`i < j`: :math:`f_{ij}(x) = \sum_{s \in S_i \cup S_j} c_{ij,s}
    \exp(-\gamma\|x - s\|^2) + b_{ij}`, evaluated per class block (each support vector's kernel times its
    libsvm dual coefficients, summed over its class: a pair reads two blocks, 1/12 of a dense pair matrix); the ovr
    score of class k adds its votes and :math:`\sigma_k / (3(|\sigma_k| + 1))`, :math:`\sigma_k` the sum of its
    signed confidences; then :math:`p_k \propto 1 / (1 + e^{a_k o_k + b_k})`."""

    #: The layout of :meth:`arrays` (stored in the model file; another layout is refused).
    LAYOUT = 2
    #: Everything :meth:`__call__` reads: what the model file stores.
    ARRAYS = (
        "classes",
        "mean",
        "scale",
        "support",
        "support_norms",
        "gamma",
        "coefficients",
        "block_starts",
        "pair_first",
        "pair_second",
        "intercept",
        "first",
        "second",
        "signed",
        "a",
        "b",
    )

    classes: np.ndarray
    mean: np.ndarray
    scale: np.ndarray
    support: np.ndarray
    support_norms: np.ndarray
    gamma: float
    coefficients: np.ndarray
    block_starts: np.ndarray
    pair_first: np.ndarray
    pair_second: np.ndarray
    intercept: np.ndarray
    first: np.ndarray
    second: np.ndarray
    signed: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def __init__(self, arrays: Mapping[str, np.ndarray]):
        missing = [name for name in self.ARRAYS if name not in arrays]
        if missing:
            raise DetectorError(f"the detector model lacks {', '.join(missing)}: run `isot train detector`")
        for name in self.ARRAYS:
            setattr(self, name, np.asarray(arrays[name]))
        self.gamma = float(arrays["gamma"])

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: np.asarray(getattr(self, name)) for name in self.ARRAYS}

    def __call__(self, features: np.ndarray) -> np.ndarray:
        """Class probabilities (N, classes) of feature rows (N, F)."""
        x = (np.atleast_2d(features) - self.mean) / self.scale
        squared = np.einsum("ij,ij->i", x, x)[:, None] + self.support_norms[None] - 2.0 * x @ self.support.T
        kernel = np.exp(-self.gamma * np.maximum(squared, 0.0))  # (N, S)
        # per class block: sum over the class's vectors of kernel x dual coefficients, (N, classes, classes - 1)
        blocks = np.add.reduceat(kernel[:, :, None] * self.coefficients[None], self.block_starts, axis=1)
        i, j = self.pair_first, self.pair_second
        decision = blocks[:, i, j - 1] + blocks[:, j, i] + self.intercept  # one-vs-one, libsvm's pairing
        confidence = decision @ self.signed
        ovr = (decision >= 0) @ self.first + (decision < 0) @ self.second + confidence / (3 * (np.abs(confidence) + 1))
        probability = 1.0 / (1.0 + np.exp(self.a * ovr + self.b))
        total = probability.sum(axis=1, keepdims=True)
        probability = np.divide(
            probability, total, out=np.full_like(probability, 1.0 / len(self.classes)), where=total != 0
        )
        probability[(probability > 1.0) & (probability <= 1.0 + 1e-5)] = 1.0
        return probability


class DetectorModel(NamedTuple):
    """The fitted SVM's evaluation, the class names of its labels and the feature parameters of its dataset."""

    class_names: tuple[str, ...]
    feature_params: dict
    probabilities: SVMProbabilities


def classify(probabilities: SVMProbabilities, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Labels (N,) and their probabilities (N,) of feature rows (N, F)."""
    probability = probabilities(features)
    best = probability.argmax(axis=1)
    return probabilities.classes[best], probability[np.arange(len(best)), best]


def read_model(path: Path) -> DetectorModel:
    """The detector model file at ``path`` (``isot train detector`` writes it: plain arrays, no pickle)."""
    if not path.is_file():
        raise DetectorError(f"no detector model at {path}: run `isot train detector`")
    with np.load(path, allow_pickle=False) as data:
        if int(data["layout"]) != SVMProbabilities.LAYOUT or int(data["features"]) != N_FEATURES:
            raise DetectorError(
                f"the detector model at {path} has layout {int(data['layout'])} on {int(data['features'])} features, "
                f"this version reads layout {SVMProbabilities.LAYOUT} on {N_FEATURES}: run `isot train detector`"
            )
        names = tuple(str(n) for n in data["class_names"])
        feature_params = dict(zip((str(k) for k in data["param_names"]), data["param_values"].tolist()))
        return DetectorModel(names, feature_params, SVMProbabilities(data))


@functools.lru_cache(maxsize=4)
def load_classifier(path: Path | None = None) -> DetectorModel:
    """The shipped detector model (``isot_cli/perception/data/detector_model.npz``), or the one at ``path``, read
    once per process; nothing is fitted at run time."""
    return read_model(Path(path) if path is not None else store.DEFAULT_DIR / store.DETECTOR_MODEL)


class Axes(NamedTuple):
    """The principal axes of a point cluster (PCA)."""

    centroid: np.ndarray  #: (3,) [m]
    values: np.ndarray  #: (3,) covariance eigenvalues, descending [m^2]
    vectors: np.ndarray  #: (3, 3) their unit eigenvectors as columns


def principal_axes(points: np.ndarray) -> Axes:
    """Centroid, covariance eigenvalues descending and their eigenvectors as columns."""
    centroid = points.mean(axis=0)
    values, vectors = np.linalg.eigh(np.cov((points - centroid).T))
    return Axes(centroid, np.maximum(values[::-1], 0.0), vectors[:, ::-1])


def surface_normals(points: np.ndarray, camera: np.ndarray, params: DetectionParams) -> o3d.geometry.PointCloud:
    """At most about :data:`FPFH_POINTS` of ``points`` (evenly strided) with normals oriented to the camera."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points[:: -(-len(points) // FPFH_POINTS)]))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=params.normal_radius, max_nn=30))
    cloud.orient_normals_towards_camera_location(camera)
    return cloud


def cluster_shape(points: np.ndarray, axes: Axes | None = None) -> Shape:
    """Centroid, principal axis (z >= 0), extents and top of a cluster (``axes``: its :func:`principal_axes`, if
    known). The principal axis is only meaningful for an elongated cluster (say :math:`e_1 > 1.5\\,e_2`); a squat one
    (a nut seen with a stub of its bolt) has none."""
    centroid, _, vectors = axes or principal_axes(points)
    extent = np.ptp((points - centroid) @ vectors, axis=0)
    axis = vectors[:, 0] if vectors[2, 0] >= 0 else -vectors[:, 0]
    along = (points - centroid) @ axis
    return Shape(centroid, axis, extent, centroid + along.max() * axis)


def cluster_features(
    points: np.ndarray, k: Intrinsics, pose: CameraPose, params: DetectionParams, axes: Axes | None = None
) -> np.ndarray:
    """The 78 shape features (module docstring) of a base-frame cluster (N, 3) [m] seen by a camera ``k`` at
    ``pose`` (``axes``: its :func:`principal_axes`, if known)."""
    camera, focal = pose.translation, k.fy
    centroid, values, vectors = axes or principal_axes(points)
    extent = np.ptp((points - centroid) @ vectors, axis=0)
    l1 = max(values[0], 1e-12)
    view = centroid - camera
    distance = np.linalg.norm(view)
    depth_span = np.ptp(points @ (view / distance))
    spacing = max(params.voxel_size, distance / focal)
    stride = max(1, len(points) // D2_POINTS)
    sample = points[::stride]
    pairs = pdist(sample)
    d2 = np.histogram(np.minimum(pairs, D2_EDGES[-1] - 1e-9), D2_EDGES)[0] / max(len(pairs), 1)
    cloud = surface_normals(points, camera, params)
    fpfh = o3d.pipelines.registration.compute_fpfh_feature(  # type: ignore[call-arg]  # open3d's stub drops the default of indices (empty: every point)
        cloud, o3d.geometry.KDTreeSearchParamHybrid(radius=params.fpfh_radius, max_nn=60)
    )
    fpfh = np.asarray(fpfh.data).mean(axis=1) / 100.0
    alignment = np.abs(np.asarray(cloud.normals) @ vectors)  # |cos| of the normals with the PCA axes
    normals = np.concatenate([np.histogram(alignment[:, i], NORMAL_EDGES)[0] for i in range(3)]) / len(alignment)
    along = (points - centroid) @ vectors[:, 0]
    radial = np.linalg.norm((points - centroid) @ vectors[:, 1:], axis=1)
    bins = np.minimum(((along - along.min()) / max(np.ptp(along), 1e-9) * PROFILE_BINS).astype(int), PROFILE_BINS - 1)
    profile = np.zeros(PROFILE_BINS)
    np.maximum.at(profile, bins, radial)  # each slice's largest distance from the axis (0 for an empty one)
    if profile[: PROFILE_BINS // 2].sum() < profile[PROFILE_BINS // 2 :].sum():
        profile = profile[::-1]  # the wider end first: independent of the axis' sign
    pixels = project(k, to_camera(pose, points))
    border = np.mean(
        (pixels[:, 0] < BORDER)
        | (pixels[:, 0] > k.width - BORDER)
        | (pixels[:, 1] < BORDER)
        | (pixels[:, 1] > k.height - BORDER)
    )
    section = (points - centroid) @ vectors[:, 1:]  # Kasa circle fit across the principal axis
    solution = np.linalg.lstsq(
        np.column_stack([2 * section, np.ones(len(section))]), (section**2).sum(axis=1), rcond=None
    )[0]
    radius = np.sqrt(max(solution[2] + solution[:2] @ solution[:2], 0.0))
    residual = np.sqrt(np.mean((np.linalg.norm(section - solution[:2], axis=1) - radius) ** 2))
    return np.concatenate(
        [
            extent,
            np.sqrt(values),
            [
                extent[1] / max(extent[0], 1e-9),
                extent[2] / max(extent[0], 1e-9),
                (values[0] - values[1]) / l1,
                (values[1] - values[2]) / l1,
                values[2] / l1,
                np.sqrt(len(points)) * spacing,
                depth_span,
            ],
            d2,
            fpfh,
            normals,
            profile,
            [min(radius, MAX_RADIUS), min(residual, MAX_RADIUS), border],
        ]
    )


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

    def segment(self, depth: np.ndarray, k: Intrinsics, pose: CameraPose, focus: np.ndarray | None = None) -> Cloud:
        """Stages ``cloud`` to ``cluster``: the processed base-frame cloud and its DBSCAN labels. With ``focus``
        (3,) [m] only points within ``focus_radius`` of it are kept."""
        return self.separate(self.filtered(depth, k, pose, focus))

    def filtered(
        self, depth: np.ndarray, k: Intrinsics, pose: CameraPose, focus: np.ndarray | None = None
    ) -> o3d.geometry.PointCloud:
        """Stages ``cloud`` and ``filter``: the base-frame cloud in the workspace crop (and the focus ball), on the
        voxel grid, without its statistical outliers."""
        p = self.params
        self.frames += 1
        start = time.perf_counter()
        camera = np.concatenate([[k.fx, k.fy, k.cx, k.cy, p.max_depth], pose.rotation.ravel(), pose.translation])
        ball = None if focus is None else np.append(focus, p.focus_radius)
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
        if len(points) >= max(p.ransac_n, 10):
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
        self, depth: np.ndarray, k: Intrinsics, pose: CameraPose, focus: np.ndarray | None = None
    ) -> list[Detection]:
        """Every candidate object of a depth image (H, W) [m], classified, with its pose in the base frame; most
        probable first. ``focus`` (3,) [m], e.g. the tracked hand of the partner, restricts the search to a ball
        of ``focus_radius`` around it (fewer clusters: faster, fewer false candidates)."""
        if self.classifier is None:
            raise DetectorError("ObjectDetector.detect needs a classifier (load_classifier())")
        clusters = self.clusters(self.segment(depth, k, pose, focus))
        start = time.perf_counter()
        detections = []
        if clusters:
            camera = pose.translation
            axes = [principal_axes(c) for c in clusters]
            features = np.array([cluster_features(c, k, pose, self.params, a) for c, a in zip(clusters, axes)])
            labels, scores = classify(self.classifier.probabilities, features)
            for points, cluster_axes, index, score in zip(clusters, axes, labels, scores):
                label = self.classifier.class_names[int(index)]
                shape = cluster_shape(points, cluster_axes)
                detections.append(
                    Detection(
                        label,
                        float(score),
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
