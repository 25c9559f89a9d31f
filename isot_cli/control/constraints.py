r"""Inequality constraints :math:`l \le A\dot q \le u`, hard at every level of the stack."""

from __future__ import annotations

import abc
import math
from typing import NamedTuple

import numpy as np

from isot_cli import constants as C
from isot_cli.config.stack import (AccelerationLimitsSpec, HumanDistanceSpec, JointLimitsSpec, SelfCollisionSpec,
                                   VelocityLimitsSpec)
from isot_cli.control.kinematics import RobotKinematics, robot_mj_model
from isot_cli.geometry import Capsule, geom_capsule, segment_closest_points


class InequalityRows(NamedTuple):
    matrix: np.ndarray  #: A (k x n)
    lower: np.ndarray  #: l (k,) [rad/s] or [m/s]
    upper: np.ndarray  #: u (k,)
    box: bool = False  #: True when ``matrix`` is the identity (bounds on qdot itself)


class Constraint(abc.ABC):
    name: str

    @abc.abstractmethod
    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows | None:
        """The rows at the current configuration, or None when nothing is active; ``dt`` is the control period."""

    def frames(self) -> tuple[str, ...]:
        return ()

    def reset(self, qdot: np.ndarray) -> None:
        """The stack became active while the arm was commanded ``qdot`` [rad/s]."""

    def commit(self, qdot: np.ndarray) -> None:
        """The stack commanded ``qdot`` [rad/s] this tick."""


class JointLimitsConstraint(Constraint):
    r""":math:`\gamma (q_L + m - q) \le \dot q \le \gamma (q_U - m - q)`: a limit is approached at most
    exponentially, at rate :math:`\gamma` [1/s]; beyond the margin the bound is 0 (no motion further out)."""

    name = "joint_limits"

    def __init__(self, spec: JointLimitsSpec, robot: RobotKinematics):
        self.margin, self.gain = spec.margin, spec.gain
        self.eye = np.eye(robot.n)

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows:
        lower = self.gain * (robot.limits.lower + self.margin - robot.q)
        upper = self.gain * (robot.limits.upper - self.margin - robot.q)
        return InequalityRows(self.eye, np.minimum(lower, 0.0), np.maximum(upper, 0.0), box=True)


class VelocityLimitsConstraint(Constraint):
    r""":math:`|\dot q_j| \le s\,\dot q_{max,j}` with Franka's 2.175 / 2.61 rad/s."""

    name = "velocity_limits"

    def __init__(self, spec: VelocityLimitsSpec, robot: RobotKinematics):
        self.eye = np.eye(robot.n)
        self.bound = spec.scale * robot.limits.velocity

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows:
        return InequalityRows(self.eye, -self.bound, self.bound, box=True)


class AccelerationLimitsConstraint(Constraint):
    r""":math:`\min(\dot q_{prev} - s\ddot q_{max}\Delta t, 0) \le \dot q \le \max(\dot q_{prev} + s\ddot q_{max}\Delta t,
    0)`: the command ramps up at Franka's acceleration limits and never flips from one bound to the other in a
    tick; stopping stays allowed, so the QP stays feasible."""

    name = "acceleration_limits"

    def __init__(self, spec: AccelerationLimitsSpec, robot: RobotKinematics):
        self.eye = np.eye(robot.n)
        self.step = spec.scale * robot.limits.acceleration
        self.previous = np.zeros(robot.n)

    def reset(self, qdot: np.ndarray) -> None:
        self.previous = np.array(qdot, dtype=float)

    def commit(self, qdot: np.ndarray) -> None:
        self.previous = qdot

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows:
        return InequalityRows(self.eye, np.minimum(self.previous - self.step * dt, 0.0),
                              np.maximum(self.previous + self.step * dt, 0.0), box=True)


def _damper(robot: RobotKinematics, frame_a: str, point_a, frame_b: str | None, point_b, distance: float,
            margin: float, gain: float) -> tuple[np.ndarray, float]:
    r"""Velocity damper on a distance: :math:`\dot d = n^T (J_b - J_a)\dot q \ge \min(-\gamma (d - m), 0)` with
    :math:`\gamma` [1/s] (Faverjon & Tournassoud 1987).

    Inside the margin the bound is 0: the pair may not get closer, but no escape speed is demanded, so that
    :math:`\dot q = 0` stays feasible and the QP never becomes infeasible because of a distance."""
    direction = np.asarray(point_b) - np.asarray(point_a)
    norm = np.linalg.norm(direction)
    normal = direction / norm if norm > 1e-9 else np.array([0.0, 0.0, 1.0])
    if distance < 0.0:  # penetrating: the closest points have swapped sides
        normal = -normal
    row = -normal @ robot.point_jacobian(frame_a, point_a)
    if frame_b is not None:
        row = row + normal @ robot.point_jacobian(frame_b, point_b)
    return row, min(-gain * (distance - margin), 0.0)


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
                                 d.pointB, d.min_distance, self.margin, self.gain)
            rows.append(row)
            bounds.append(bound)
        if not rows:
            return None
        return InequalityRows(np.array(rows), np.array(bounds), np.full(len(rows), np.inf))


def robot_capsules(bodies: tuple[str, ...]) -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """(body, local start, local end, radius) of the collision geoms of ``bodies`` (see :func:`geom_capsule`)."""
    model = robot_mj_model()
    return [(model.body(model.geom_bodyid[g]).name, *geom_capsule(model, g)) for g in range(model.ngeom)
            if model.geom_contype[g] and model.body(model.geom_bodyid[g]).name in bodies]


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
        # (body, local start, local end, radius, bounding-sphere radius)
        self.capsules = [(body, start, end, radius, 0.5 * float(np.linalg.norm(end - start)) + radius)
                         for body, start, end, radius in robot_capsules(self.robot_links)]
        self.obstacles: list[Capsule] = []

    def frames(self) -> tuple[str, ...]:
        return self.robot_links

    def set_obstacles(self, obstacles: list[Capsule]) -> None:
        """The human's capsules now (base frame); those of bodies not in ``human_links`` are ignored."""
        self.obstacles = [o for o in obstacles if o.body in self.human_links]
        if self.obstacles:
            starts = np.array([o.start for o in self.obstacles])
            ends = np.array([o.end for o in self.obstacles])
            self._obstacle_centres = 0.5 * (starts + ends)
            self._obstacle_bounds = 0.5 * np.linalg.norm(ends - starts, axis=1) + [o.radius for o in self.obstacles]

    def closest(self, robot: RobotKinematics, within: float = np.inf):
        """Yield (robot body, robot point, obstacle point, surface distance [m]) per robot capsule and obstacle
        whose bounding spheres are less than ``within`` apart (the exact distance is computed only for those)."""
        if not self.obstacles:
            return
        for body, start, end, radius, bound in self.capsules:
            pose = robot.pose(body)
            a, b = pose.position + pose.rotation @ start, pose.position + pose.rotation @ end
            offsets = self._obstacle_centres - 0.5 * (a + b)
            gaps = np.sqrt(np.einsum("ij,ij->i", offsets, offsets)) - bound - self._obstacle_bounds
            for i in np.flatnonzero(gaps <= within):
                obstacle = self.obstacles[i]
                pa, pb = segment_closest_points(a, b, obstacle.start, obstacle.end)
                d = pb - pa
                yield body, pa, pb, math.sqrt(float(d @ d)) - radius - obstacle.radius

    def rows(self, robot: RobotKinematics, dt: float) -> InequalityRows | None:
        rows, bounds = [], []
        for body, pa, pb, distance in self.closest(robot, within=self.activation):
            if distance > self.activation:
                continue
            row, bound = _damper(robot, body, pa, None, pb, distance, self.min_distance, self.gain)
            rows.append(row)
            bounds.append(bound)
        if not rows:
            return None
        return InequalityRows(np.array(rows), np.array(bounds), np.full(len(rows), np.inf))


CONSTRAINT_TYPES: dict[str, type[Constraint]] = {
    "joint_limits": JointLimitsConstraint,
    "velocity_limits": VelocityLimitsConstraint,
    "acceleration_limits": AccelerationLimitsConstraint,
    "self_collision": SelfCollisionConstraint,
    "human_distance": HumanDistanceConstraint,
}
