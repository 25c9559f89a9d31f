r"""Depth camera errors: what a structured-light or active-stereo camera makes of the renderer's exact depth.

Per image (:meth:`DepthErrorModel.image`), in this order:

1. **lateral noise**: each pixel reads the depth of a pixel displaced by :math:`\mathcal N(0, \sigma_L)` [px]
   (``lateral_px`` at the real sensor's resolution, rescaled to the simulated camera's focal length);
2. **shadow holes**: a pixel whose surface the projector (structured light) or the second imager (stereo) cannot
   see, ``baseline`` to the camera's right, is invalid: along an image row a point is hidden when a nearer point
   to its right maps to the same or a smaller column of the second view, :math:`u' = u - f B / z`;
3. **edge pixels**: a pixel next to a depth step above ``edge_jump`` is invalid (mixed pixels at silhouettes);
4. **axial noise** :math:`\mathcal N(0, \sigma_z)` with, for structured light (Nguyen et al. 2012),

   .. math:: \sigma_z = a + b (z - z_0)^2 + [\theta > 60^\circ]\ \frac{c}{\sqrt z}\frac{\theta^2}{(\pi/2-\theta)^2}

   (:math:`\theta` the angle between the surface normal and the pixel's ray) and, for active stereo
   (Grunnet-Jepsen et al. 2018), :math:`\sigma_z = z^2 s / (f B)`;
5. **quantisation**: the disparity :math:`f B / z` to ``disparity_step`` (structured light) or the depth to
   ``depth_unit`` (stereo), both at the real sensor's focal length.

Invalid pixels read 0, as a depth camera reports them. Sparse readings (:meth:`DepthErrorModel.values`: the
tracker's keypoint windows, which are ray-cast, not rendered) get steps 4 and 5 with :math:`\theta = 0`.
"""

from __future__ import annotations

import math

import numpy as np

from isot_cli.config.sensing import StereoDepth, StructuredLightDepth
from isot_cli.perception.camera import Intrinsics

#: Above this surface angle the structured-light model adds its grazing term [rad].
GRAZING = math.radians(60.0)


class DepthErrorModel:
    """The errors of one depth camera (``spec``) on images of the simulated camera ``k``."""

    def __init__(self, spec: StructuredLightDepth | StereoDepth, k: Intrinsics):
        self.spec, self.k = spec, k
        self.scale = spec.scale

    def sigma_z(self, z: np.ndarray | float, theta: np.ndarray | float = 0.0) -> np.ndarray:
        """The axial SD [m] at range ``z`` [m] and surface angle ``theta`` [rad], before ``scale``."""
        z = np.asarray(z, dtype=float)
        s = self.spec
        if isinstance(s, StereoDepth):
            return z * z * s.subpixel / (s.focal_px * s.baseline)
        theta = np.minimum(np.asarray(theta, dtype=float), math.pi / 2 - 1e-3)
        grazing = np.where(theta > GRAZING, s.angle_term / np.sqrt(np.maximum(z, 1e-6)), 0.0)
        return (
            s.axial_base
            + s.axial_quadratic * (z - s.axial_min_range) ** 2
            + grazing * theta**2 / (math.pi / 2 - theta) ** 2
        )

    def quantize(self, z: np.ndarray) -> np.ndarray:
        """Depth [m] rounded as the sensor reports it (``scale`` multiplies the step)."""
        s = self.spec
        if isinstance(s, StereoDepth):
            step = s.depth_unit * self.scale
            return np.round(z / step) * step
        fb = s.focal_px * s.baseline
        step = s.disparity_step * self.scale
        disparity = np.round(fb / np.maximum(z, 1e-6) / step) * step
        return np.where(disparity > 0, fb / np.maximum(disparity, 1e-12), 0.0)

    def values(self, z: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Sparse readings: axial noise and quantisation of depths ``z`` [m] (non-finite stay as they are)."""
        z = np.asarray(z, dtype=float)
        if self.scale == 0:
            return z.copy()
        ok = np.isfinite(z) & (z > 0)
        out = z.copy()
        noisy = z[ok] + rng.normal(0.0, 1.0, ok.sum()) * self.scale * self.sigma_z(z[ok])
        out[ok] = self.quantize(noisy)
        return out

    def image(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The camera's reading of the exact depth image (H, W) [m] (module docstring); invalid pixels 0."""
        if self.scale == 0:
            return depth.copy()
        s, k = self.spec, self.k
        z = np.asarray(depth, dtype=float)
        h, w = z.shape
        lateral = s.lateral_px * self.scale * k.fx / s.focal_px  # the sensor's pixels in the simulated camera's
        dv = np.rint(rng.normal(0.0, lateral, (h, w))).astype(int)
        du = np.rint(rng.normal(0.0, lateral, (h, w))).astype(int)
        rows = np.clip(np.arange(h)[:, None] + dv, 0, h - 1)
        cols = np.clip(np.arange(w)[None, :] + du, 0, w - 1)
        z = z[rows, cols]
        valid = np.isfinite(z) & (z > 0)
        safe = np.where(valid, z, np.inf)
        # 2. shadows: the second view's column u' = u - f B / z; hidden when a point to the right has u' at most ours
        shifted = np.arange(w)[None, :] - k.fx * s.baseline / safe
        right_min = np.minimum.accumulate(shifted[:, ::-1], axis=1)[:, ::-1]
        hidden = np.zeros_like(valid)
        hidden[:, :-1] = shifted[:, :-1] > right_min[:, 1:]
        # 3. edges: a step above edge_jump to a 4-neighbour
        jump = np.zeros_like(valid)
        down = np.abs(np.diff(safe, axis=0)) > s.edge_jump / self.scale
        across = np.abs(np.diff(safe, axis=1)) > s.edge_jump / self.scale
        jump[1:] |= down
        jump[:-1] |= down
        jump[:, 1:] |= across
        jump[:, :-1] |= across
        valid &= ~hidden & ~jump
        # 4. axial noise, with the surface angle from the image's normals for structured light
        theta = self._surface_angle(np.where(valid, z, np.nan)) if isinstance(s, StructuredLightDepth) else 0.0
        noisy = z + rng.normal(0.0, 1.0, z.shape) * self.scale * np.nan_to_num(
            self.sigma_z(np.where(valid, z, 1.0), theta)
        )
        out = np.where(valid, self.quantize(noisy), 0.0)
        return out.astype(depth.dtype)

    def _surface_angle(self, z: np.ndarray) -> np.ndarray:
        """The angle [rad] between each pixel's surface normal (from the deprojected neighbours) and its ray; 0
        where a neighbour is missing."""
        k = self.k
        h, w = z.shape
        u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
        points = np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=-1)
        du = np.gradient(points, axis=1)
        dv = np.gradient(points, axis=0)
        normal = np.cross(du, dv)
        ray = points / np.linalg.norm(points, axis=-1, keepdims=True)
        cosine = np.abs(np.sum(normal * ray, axis=-1)) / np.maximum(np.linalg.norm(normal, axis=-1), 1e-12)
        return np.nan_to_num(np.arccos(np.clip(cosine, 0.0, 1.0)), nan=0.0)
