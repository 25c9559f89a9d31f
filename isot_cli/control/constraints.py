r"""Inequality constraints :math:`l \le A\dot q \le u`, hard at every level of the stack."""

from __future__ import annotations

import abc
from typing import NamedTuple

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.config.stack import HumanDistanceSpec, JointLimitsSpec, SelfCollisionSpec, VelocityLimitsSpec
from isot_cli.control.kinematics import RobotKinematics, robot_mj_model


class InequalityRows(NamedTuple):
    matrix: np.ndarray  #: A (k x n)
    lower: np.ndarray  #: l (k,) [rad/s] or [m/s]
    upper: np.ndarray  #: u (k,)
    box: bool = False  #: True when ``matrix`` is the identity (bounds on qdot itself)


class Capsule(NamedTuple):
    """A segment with a radius, in the base frame [m]."""

    start: np.ndarray
    end: np.ndarray
    radius: float


class Constraint(abc.ABC):
    name: str

    @abc.abstractmethod
    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows | None:
        """The rows at the current configuration, or None when nothing is active; ``dt`` is the control period."""

    def frames(self) -> tuple[str, ...]:
        return ()


class JointLimitsConstraint(Constraint):
    r""":math:`\gamma (q_L + m - q)/\Delta t \le \dot q \le \gamma (q_U - m - q)/\Delta t`: the next position stays
    inside the range, approaching a limit at most geometrically (gain :math:`\gamma`)."""

    name = "joint_limits"

    def __init__(self, spec: JointLimitsSpec, robot: RobotKinematics):
        self.margin, self.gain = spec.margin, spec.gain
        self.eye = np.eye(robot.n)

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows:
        lower = self.gain * (robot.limits.lower + self.margin - robot.q) / dt
        upper = self.gain * (robot.limits.upper - self.margin - robot.q) / dt
        return InequalityRows(self.eye, np.minimum(lower, 0.0), np.maximum(upper, 0.0), box=True)


class VelocityLimitsConstraint(Constraint):
    r""":math:`|\dot q_j| \le s\,\dot q_{max,j}` with Franka's 2.175 / 2.61 rad/s."""

    name = "velocity_limits"

    def __init__(self, spec: VelocityLimitsSpec, robot: RobotKinematics):
        self.eye = np.eye(robot.n)
        self.bound = spec.scale * robot.limits.velocity

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows:
        return InequalityRows(self.eye, -self.bound, self.bound, box=True)


def _damper(robot: RobotKinematics, frame_a: str, point_a, frame_b: str | None, point_b, distance: float,
            margin: float, gain: float, dt: float) -> tuple[np.ndarray, float]:
    r"""Velocity damper on a distance: :math:`\dot d = n^T (J_b - J_a)\dot q \ge -\gamma (d - m)/\Delta t`."""
    direction = np.asarray(point_b) - np.asarray(point_a)
    norm = np.linalg.norm(direction)
    normal = direction / norm if norm > 1e-9 else np.array([0.0, 0.0, 1.0])
    if distance < 0.0:  # penetrating: the closest points have swapped sides
        normal = -normal
    row = -normal @ robot.point_jacobian(frame_a, point_a)
    if frame_b is not None:
        row = row + normal @ robot.point_jacobian(frame_b, point_b)
    return row, -gain * (distance - margin) / dt


class SelfCollisionConstraint(Constraint):
    """Keeps every enabled pair of robot collision geoms at least ``margin`` apart (PlaCo/coal distances)."""

    name = "self_collision"

    def __init__(self, spec: SelfCollisionSpec, robot: RobotKinematics):
        self.margin, self.activation, self.gain = spec.margin, spec.activation, spec.gain

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows | None:
        rows, bounds = [], []
        for d in robot.distances():
            if d.min_distance > self.activation:
                continue
            row, bound = _damper(robot, robot.geometry_frame(d.objA), d.pointA, robot.geometry_frame(d.objB),
                                 d.pointB, d.min_distance, self.margin, self.gain, dt)
            rows.append(row)
            bounds.append(bound)
        if not rows:
            return None
        return InequalityRows(np.array(rows), np.array(bounds), np.full(len(rows), np.inf))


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


def robot_capsules(bodies: tuple[str, ...]) -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """(body, local start, local end, radius) of the collision capsules of ``bodies``; boxes become the capsule
    along their longest axis with the radius of their largest cross-section half-size."""
    model = robot_mj_model()
    out = []
    for g in range(model.ngeom):
        body = model.body(model.geom_bodyid[g]).name
        if body not in bodies or not model.geom_contype[g]:
            continue
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        rot = rot.reshape(3, 3)
        size = model.geom_size[g]
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            axis, half, radius = rot[:, 2], size[1], size[0]
        elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            k = int(np.argmax(size))
            axis, half = rot[:, k], size[k]
            radius = float(np.max(np.delete(size, k)))
            half = max(half - radius, 0.0)
        else:
            axis, half, radius = rot[:, 2], 0.0, float(size[0])
        centre = model.geom_pos[g]
        out.append((body, centre - half * axis, centre + half * axis, float(radius)))
    return out


class HumanDistanceConstraint(Constraint):
    """Minimum distance between robot link capsules and the human's segment capsules.

    The human capsules are given each tick by :meth:`set_obstacles` (from the simulator's ground truth, or from
    perception); nothing is active until then.
    """

    name = "human_distance"
    DEFAULT_ROBOT_LINKS = ("link3", "link4", "link5", "link6", "link7", "hand")
    DEFAULT_HUMAN_LINKS = C.HUMAN_LINK_BODIES

    def __init__(self, spec: HumanDistanceSpec, robot: RobotKinematics):
        self.min_distance, self.activation, self.gain = spec.min_distance, spec.activation, spec.gain
        self.robot_links = tuple(spec.robot_links or self.DEFAULT_ROBOT_LINKS)
        self.human_links = tuple(spec.human_links or self.DEFAULT_HUMAN_LINKS)
        self.capsules = robot_capsules(self.robot_links)
        self.obstacles: list[Capsule] = []

    def frames(self) -> tuple[str, ...]:
        return self.robot_links

    def set_obstacles(self, obstacles: list[Capsule]) -> None:
        self.obstacles = list(obstacles)

    def closest(self, robot: RobotKinematics):
        """Yield (robot body, robot point, obstacle point, surface distance [m]) per robot capsule and obstacle."""
        for body, start, end, radius in self.capsules:
            pose = robot.pose(body)
            a, b = pose.position + pose.rotation @ start, pose.position + pose.rotation @ end
            for obstacle in self.obstacles:
                pa, pb = segment_closest_points(a, b, obstacle.start, obstacle.end)
                yield body, pa, pb, float(np.linalg.norm(pb - pa)) - radius - obstacle.radius

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows | None:
        rows, bounds = [], []
        for body, pa, pb, distance in self.closest(robot):
            if distance > self.activation:
                continue
            row, bound = _damper(robot, body, pa, None, pb, distance, self.min_distance, self.gain, dt)
            rows.append(row)
            bounds.append(bound)
        if not rows:
            return None
        return InequalityRows(np.array(rows), np.array(bounds), np.full(len(rows), np.inf))


CONSTRAINT_TYPES: dict[str, type[Constraint]] = {
    "joint_limits": JointLimitsConstraint,
    "velocity_limits": VelocityLimitsConstraint,
    "self_collision": SelfCollisionConstraint,
    "human_distance": HumanDistanceConstraint,
}
