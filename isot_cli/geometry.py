"""Capsules and closest points: the geometry shared by the controller's distance constraints and the models."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np


class Capsule(NamedTuple):
    """A segment with a radius, in the base frame [m]; ``body`` names what it belongs to."""

    start: np.ndarray
    end: np.ndarray
    radius: float
    body: str = ""


def segment_closest_points(p1, q1, p2, q2) -> tuple[np.ndarray, np.ndarray]:
    """Closest points between segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection, 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    if a <= 1e-12 and e <= 1e-12:
        return p1, p2
    if a <= 1e-12:
        s, t = 0.0, np.clip(f / e, 0.0, 1.0)
    else:
        c = d1 @ r
        if e <= 1e-12:
            s, t = np.clip(-c / a, 0.0, 1.0), 0.0
        else:
            b = d1 @ d2
            denom = a * e - b * b
            s = np.clip((b * f - c * e) / denom, 0.0, 1.0) if denom > 1e-12 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = np.clip(-c / a, 0.0, 1.0), 0.0
            elif t > 1.0:
                s, t = np.clip((b - c) / a, 0.0, 1.0), 1.0
    return p1 + s * d1, p2 + t * d2


def geom_capsule(model: mujoco.MjModel, geom: int) -> tuple[np.ndarray, np.ndarray, float]:
    """A geom as a capsule in its body's frame: (start, end, radius). Capsules and cylinders are exact (a cylinder
    is bounded by the capsule of its radius), a box becomes the capsule along its longest axis with the radius of
    its largest cross-section half-size, anything else the sphere of its first size."""
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
    rotation = rotation.reshape(3, 3)
    size = model.geom_size[geom]
    kind = model.geom_type[geom]
    if kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        axis, half, radius = rotation[:, 2], float(size[1]), float(size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_BOX:
        k = int(np.argmax(size))
        radius = float(np.max(np.delete(size, k)))
        axis, half = rotation[:, k], max(float(size[k]) - radius, 0.0)
    else:
        axis, half, radius = rotation[:, 2], 0.0, float(size[0])
    centre = model.geom_pos[geom]
    return centre - half * axis, centre + half * axis, radius
