"""Cartesian tasks: paper Eq. 6 (position error and masked quaternion orientation error)."""

from __future__ import annotations

import mujoco
import numpy as np

from isot_cli.config.stack import CartesianSpec, OrientationSpec, PositionSpec
from isot_cli.control.kinematics import RobotKinematics
from isot_cli.control.tasks.base import Task, TaskRows, cap_norm


def quaternion(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).ravel())
    return quat


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def orientation_error(rotation: np.ndarray, desired: np.ndarray) -> np.ndarray:
    r"""Quaternion orientation error of Eq. 6 (Siciliano et al. 2009, Eq. 3.91), base-frame axes [rad-ish]:

    .. math:: e_o = \eta\,\epsilon_d - \eta_d\,\epsilon - S(\epsilon_d)\,\epsilon

    with :math:`(\eta, \epsilon)` the current and :math:`(\eta_d, \epsilon_d)` the desired unit quaternion. The
    desired quaternion's sign is chosen on the current one's hemisphere, so the error is the short way round;
    :math:`\|e_o\| = \sin(\theta/2)` for an error angle :math:`\theta`.
    """
    current, target = quaternion(rotation), quaternion(desired)
    if current @ target < 0.0:
        target = -target
    eta, eps = current[0], current[1:]
    eta_d, eps_d = target[0], target[1:]
    return eta * eps_d - eta_d * eps - skew(eps_d) @ eps


def minimum_jerk(s: float) -> float:
    """Flash & Hogan (1985) minimum-jerk time scaling on s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s ** 3 * (10.0 - 15.0 * s + 6.0 * s ** 2)


class _Reference:
    """A pose reference that starts at the current state and moves to the target along a minimum-jerk path."""

    def __init__(self) -> None:
        self.start_position = self.goal_position = np.zeros(3)
        self.start_rotation = self.goal_rotation = np.eye(3)
        self.t0, self.duration = 0.0, 0.0

    def hold(self, position: np.ndarray, rotation: np.ndarray, t: float) -> None:
        self.start_position = self.goal_position = np.array(position)
        self.start_rotation = self.goal_rotation = np.array(rotation)
        self.t0, self.duration = t, 0.0

    def move(self, current: tuple[np.ndarray, np.ndarray], position, rotation, t: float, duration: float) -> None:
        self.start_position, self.start_rotation = np.array(current[0]), np.array(current[1])
        self.goal_position = self.start_position if position is None else np.asarray(position, dtype=float)
        self.goal_rotation = self.start_rotation if rotation is None else np.asarray(rotation, dtype=float)
        self.t0, self.duration = t, max(duration, 0.0)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if self.duration <= 0.0 or t >= self.t0 + self.duration:
            return self.goal_position, self.goal_rotation
        s = minimum_jerk((t - self.t0) / self.duration)
        position = self.start_position + s * (self.goal_position - self.start_position)
        delta = self.goal_rotation @ self.start_rotation.T
        axis_angle = np.empty(3)
        mujoco.mju_quat2Vel(axis_angle, quaternion(delta), 1.0)
        step = np.empty(4)
        mujoco.mju_axisAngle2Quat(step, axis_angle / max(np.linalg.norm(axis_angle), 1e-12),
                                  s * np.linalg.norm(axis_angle))
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, step)
        return position, rotation.reshape(3, 3) @ self.start_rotation


class PoseTask(Task):
    """Shared machinery of the position, orientation and Cartesian tasks."""

    position_mask: np.ndarray
    orientation_mask: np.ndarray
    max_speed = np.inf
    max_angular_speed = np.inf

    def __init__(self, spec, robot: RobotKinematics):
        super().__init__(spec, robot)
        self.frame = spec.frame
        self.reference = _Reference()
        if self.frame in robot.frames:
            pose = robot.pose(self.frame)
            self.reference.hold(pose.position, pose.rotation, 0.0)

    @property
    def dim(self) -> int:
        return int(self.position_mask.sum() + self.orientation_mask.sum())

    def frames(self) -> tuple[str, ...]:
        return (self.frame,)

    def reset(self, robot: RobotKinematics, t: float) -> None:
        pose = robot.pose(self.frame)
        self.reference.hold(pose.position, pose.rotation, t)

    def set_target(self, robot: RobotKinematics, t: float, position=None, rotation=None, duration: float = 0.0):
        """Move the reference from the current pose to (``position`` [m], ``rotation``) in ``duration`` [s]."""
        pose = robot.pose(self.frame)
        self.reference.move((pose.position, pose.rotation), position, rotation, t, duration)

    @property
    def target(self) -> tuple[np.ndarray, np.ndarray]:
        return self.reference.goal_position, self.reference.goal_rotation

    def rows(self, robot: RobotKinematics, t: float) -> TaskRows:
        pose = robot.pose(self.frame)
        J = robot.jacobian(self.frame)
        position_d, rotation_d = self.reference.at(t)
        e_p = (position_d - pose.position)[self.position_mask]
        e_o = orientation_error(pose.rotation, rotation_d)[self.orientation_mask]
        v = cap_norm(self.gain * e_p, self.max_speed)
        w = cap_norm(self.gain * e_o, self.max_angular_speed)
        jacobian = np.vstack([J[:3][self.position_mask], J[3:][self.orientation_mask]])
        return TaskRows(jacobian, np.concatenate([v, w]), np.concatenate([e_p, e_o]))


class CartesianTask(PoseTask):
    r"""Paper Eq. 6: :math:`\chi_0 = [P^d - P;\ \Gamma e_o]`, task Jacobian :math:`J_0 = [J_p;\ \Gamma J_o]`.

    With ``orientation_mask: [1, 1, 0]`` (the paper's :math:`\Gamma`) the task is 5-D and the rotation about the
    base z axis is left to the lower levels. Linear and angular rates are capped at ``max_speed`` [m/s] and
    ``max_angular_speed`` [rad/s].
    """

    def __init__(self, spec: CartesianSpec, robot: RobotKinematics):
        super().__init__(spec, robot)
        self.position_mask = np.array(spec.position_mask, dtype=bool)
        self.orientation_mask = np.array(spec.orientation_mask, dtype=bool)
        self.max_speed, self.max_angular_speed = spec.max_speed, spec.max_angular_speed


class PositionTask(PoseTask):
    """Position of a frame [m] (masked components), rate capped at ``max_speed`` [m/s]."""

    def __init__(self, spec: PositionSpec, robot: RobotKinematics):
        super().__init__(spec, robot)
        self.position_mask = np.array(spec.mask, dtype=bool)
        self.orientation_mask = np.zeros(3, dtype=bool)
        self.max_speed = spec.max_speed


class OrientationTask(PoseTask):
    """Orientation of a frame (masked components of :func:`orientation_error`), capped at [rad/s]."""

    def __init__(self, spec: OrientationSpec, robot: RobotKinematics):
        super().__init__(spec, robot)
        self.position_mask = np.zeros(3, dtype=bool)
        self.orientation_mask = np.array(spec.mask, dtype=bool)
        self.max_angular_speed = spec.max_angular_speed
