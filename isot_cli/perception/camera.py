r"""Pinhole cameras of the scene: intrinsics, projection, deprojection (paper Eq. 40) and the camera-to-base
transform (Eq. 41 / Eq. 11), and headless depth rendering with MuJoCo's renderer (``MUJOCO_GL=egl``).

MuJoCo cameras look along their local :math:`-z` with :math:`+y` up; image pixels have their origin at the top-left
corner with :math:`v` growing downwards (as the ``camprojection`` sensor reports them). The optical frame used here
(OpenCV convention: :math:`x` right, :math:`y` down, :math:`z` forward) is the MuJoCo camera frame rotated by
:math:`\pi` about :math:`x`.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

#: MuJoCo camera frame -> optical frame (x right, y down, z forward).
_OPTICAL = np.diag([1.0, -1.0, -1.0])


class Intrinsics(NamedTuple):
    r"""Pinhole intrinsics: focal lengths in pixels :math:`f/s_x, f/s_y` and the principal point :math:`c_x, c_y`."""

    fx: float  #: [px]
    fy: float  #: [px]
    cx: float  #: [px]
    cy: float  #: [px]
    width: int  #: [px]
    height: int  #: [px]


def intrinsics(model: mujoco.MjModel, camera: int) -> Intrinsics:
    """Intrinsics of a MuJoCo camera with ``fovy`` (vertical field of view) and a positive ``resolution``, with the
    pixel-centre convention of MuJoCo's ``camprojection`` sensor (pixel (0, 0) is the top-left corner)."""
    width, height = (int(v) for v in model.cam_resolution[camera])
    if width <= 0 or height <= 0:
        raise ValueError(f"camera {model.cam(camera).name!r} needs a positive resolution")
    f = 0.5 * height / np.tan(np.deg2rad(model.cam_fovy[camera]) / 2)
    return Intrinsics(f, f, 0.5 * width, 0.5 * height, width, height)


class CameraPose(NamedTuple):
    """The optical frame in the robot base (world) frame: :math:`p_b = R\\,p_c + l`."""

    rotation: np.ndarray  #: (3, 3) :math:`R_c^b`
    translation: np.ndarray  #: (3,) :math:`l` [m]


def camera_pose(data: mujoco.MjData, camera: int) -> CameraPose:
    """The optical frame of ``camera`` now (the robot base frame is MuJoCo's world frame)."""
    return CameraPose(data.cam_xmat[camera].reshape(3, 3) @ _OPTICAL, data.cam_xpos[camera].copy())


def project(k: Intrinsics, points: np.ndarray) -> np.ndarray:
    """Pixel coordinates (I_x, I_y) of optical-frame points (N, 3) [m] -> (N, 2) [px]."""
    points = np.atleast_2d(points)
    return np.column_stack([k.fx * points[:, 0] / points[:, 2] + k.cx, k.fy * points[:, 1] / points[:, 2] + k.cy])


def deproject(k: Intrinsics, pixels: np.ndarray, depth: np.ndarray) -> np.ndarray:
    r"""Paper Eq. 40: :math:`X_c = (I_x - c_x)\,p_d / (f/s_x)`, :math:`Y_c = (I_y - c_y)\,p_d / (f/s_y)`,
    :math:`Z_c = p_d`. ``pixels`` (N, 2) [px], ``depth`` (N,) [m] -> optical-frame points (N, 3) [m]."""
    pixels = np.atleast_2d(pixels)
    depth = np.asarray(depth, dtype=float).reshape(-1)
    return np.column_stack([(pixels[:, 0] - k.cx) * depth / k.fx, (pixels[:, 1] - k.cy) * depth / k.fy, depth])


def to_base(pose: CameraPose, points: np.ndarray) -> np.ndarray:
    r"""Paper Eq. 41 (and Eq. 11 for the eye-in-hand camera, whose pose already composes :math:`T_e^b T_c^e`):
    :math:`P = R_c^b P_c + l`. (N, 3) -> (N, 3) [m]."""
    return np.atleast_2d(points) @ pose.rotation.T + pose.translation


def to_camera(pose: CameraPose, points: np.ndarray) -> np.ndarray:
    """Inverse of :func:`to_base`: base-frame points (N, 3) -> optical frame [m]."""
    return (np.atleast_2d(points) - pose.translation) @ pose.rotation


def depth_image_points(k: Intrinsics, depth: np.ndarray, max_depth: float) -> np.ndarray:
    """Every pixel of a depth image (H, W) [m] with ``0 < depth < max_depth`` deprojected at its centre (Eq. 40)
    -> optical-frame points (N, 3) [m]."""
    v, u = np.nonzero((depth > 0) & (depth < max_depth))
    return deproject(k, np.column_stack([u + 0.5, v + 0.5]), depth[v, u])


class DepthCamera:
    """The depth [m] (distance along the optical axis) seen by one camera of ``model`` at its resolution: the whole
    image rendered (:meth:`render`, MuJoCo's renderer, headless with ``MUJOCO_GL=egl``), or chosen pixels ray-cast
    (:meth:`depth_at`, ``mj_multiRay`` against the geoms the renderer draws: the same surfaces, without rendering
    the pixels nobody reads). The OpenGL context is made on the first render, in the process that renders (after a
    fork)."""

    def __init__(self, model: mujoco.MjModel, camera: str):
        self.model = model
        self.id = model.cam(camera).id
        self.intrinsics = intrinsics(model, self.id)
        self.renderer: mujoco.Renderer | None = None
        self.scene_option = mujoco.MjvOption()
        self.scene_option.sitegroup[:] = 0  # sites are markers, not surfaces
        self.geomgroup = np.asarray(self.scene_option.geomgroup, dtype=np.uint8)  # what the renderer draws

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The depth image (H, W) float32 [m], MuJoCo's renderer output (already linear in metres)."""
        if self.renderer is None:
            # without multisampling and with a 1 x 1 shadow map: the depth read back is the same (tested); a
            # software render costs 1.4 instead of 2.1 ms, its context 32 instead of 135 ms
            quality = self.model.vis.quality
            kept = quality.offsamples, quality.shadowsize
            quality.offsamples, quality.shadowsize = 0, 1
            try:
                self.renderer = mujoco.Renderer(self.model, self.intrinsics.height, self.intrinsics.width)
            finally:
                quality.offsamples, quality.shadowsize = kept
            self.renderer.enable_depth_rendering()
        self.renderer.update_scene(data, camera=self.id, scene_option=self.scene_option)
        return self.renderer.render()

    def depth_at(self, data: mujoco.MjData, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        r"""Depth [m] at integer pixels (u, v) (N,), through the pixel centres; inf where no surface is hit. A ray
        :math:`p + x\,R\,(\tilde u, \tilde v, 1)` (Eq. 40 inverted) meets the surface at :math:`x` = the depth."""
        k, pose = self.intrinsics, self.pose(data)
        rays = np.column_stack([(u + 0.5 - k.cx) / k.fx, (v + 0.5 - k.cy) / k.fy, np.ones(len(u))]) @ pose.rotation.T
        depth = np.empty(len(u))
        mujoco.mj_multiRay(
            self.model,
            data,
            pose.translation,
            rays.ravel(),
            self.geomgroup,
            True,
            -1,
            np.empty(len(u), np.int32),
            depth,
            None,
            len(u),
            np.inf,
        )
        depth[depth < 0] = np.inf
        return depth

    def pose(self, data: mujoco.MjData) -> CameraPose:
        return camera_pose(data, self.id)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
