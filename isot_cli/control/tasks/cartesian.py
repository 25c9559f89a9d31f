"""Cartesian tasks: paper Eq. 6 (position error and masked quaternion orientation error)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from isot_cli.config.stack import CartesianSpec, OrientationSpec, PositionSpec
from isot_cli.control.kinematics import RobotKinematics
from isot_cli.control.tasks.base import Task, TaskRows


def quaternion(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).ravel())
    return quat


def quaternion_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    r""":func:`orientation_error` from unit quaternions (w, x, y, z): the vector part of
    :math:`\zeta_d \otimes \zeta^{-1}`, which expands to Eq. 6's :math:`\eta\epsilon_d - \eta_d\epsilon -
    S(\epsilon_d)\epsilon`; the sign is taken on the short way round."""
    inverse = np.empty(4)
    mujoco.mju_negQuat(inverse, current)
    product = np.empty(4)
    mujoco.mju_mulQuat(product, target, inverse)
    return product[1:] if product[0] >= 0.0 else -product[1:]


def orientation_error(rotation: np.ndarray, desired: np.ndarray) -> np.ndarray:
    r"""Quaternion orientation error of Eq. 6 (Siciliano et al. 2009, Eq. 3.91), base-frame axes:

    .. math:: e_o = \eta\,\epsilon_d - \eta_d\,\epsilon - S(\epsilon_d)\,\epsilon

    with :math:`(\eta, \epsilon)` the current and :math:`(\eta_d, \epsilon_d)` the desired unit quaternion. The
    desired quaternion's sign is chosen on the current one's hemisphere, so the error is the short way round;
    :math:`\|e_o\| = \sin(\theta/2)` for an error angle :math:`\theta`.
    """
    return quaternion_error(quaternion(rotation), quaternion(desired))


def minimum_jerk(s: float) -> float:
    """Flash & Hogan (1985) minimum-jerk time scaling on s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s ** 3 * (10.0 - 15.0 * s + 6.0 * s ** 2)


class _Reference:
    """A pose reference that starts at the current state and moves to the target along a minimum-jerk path
    (straight line for the position, constant-axis rotation for the orientation); its twist is fed forward."""

    def __init__(self) -> None:
        self.start_position = self.goal_position = np.zeros(3)
        self.start_quat = self.goal_quat = np.array([1.0, 0.0, 0.0, 0.0])
        self.t0, self.duration = 0.0, 0.0

    @property
    def goal_rotation(self) -> np.ndarray:
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, self.goal_quat)
        return rotation.reshape(3, 3)

    def hold(self, position: np.ndarray, rotation: np.ndarray, t: float) -> None:
        self.start_position = self.goal_position = np.array(position)
        self.start_quat = self.goal_quat = quaternion(rotation)
        self.t0, self.duration = t, 0.0

    def move(self, current: tuple[np.ndarray, np.ndarray], position, rotation, t: float, duration: float) -> None:
        self.start_position, self.start_quat = np.array(current[0]), quaternion(current[1])
        self.goal_position = self.start_position if position is None else np.asarray(position, dtype=float)
        self.goal_quat = self.start_quat if rotation is None else quaternion(rotation)
        self.t0, self.duration = t, max(duration, 0.0)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference position [m], unit quaternion and base-frame twist [v; omega] ([m/s], [rad/s]) at ``t``."""
        if self.duration <= 0.0 or t >= self.t0 + self.duration:
            return self.goal_position, self.goal_quat, _ZERO_TWIST
        u = (t - self.t0) / self.duration
        s = minimum_jerk(u)
        s_dot = 30.0 * u ** 2 * (1.0 - u) ** 2 / self.duration
        position = self.start_position + s * (self.goal_position - self.start_position)
        delta = np.empty(3)
        mujoco.mju_subQuat(delta, self.goal_quat, self.start_quat)  # axis * angle, in the start frame
        quat = self.start_quat.copy()
        mujoco.mju_quatIntegrate(quat, delta, s)
        omega = np.empty(3)
        mujoco.mju_rotVecQuat(omega, delta, self.start_quat)  # the rotation axis is fixed: world = start frame
        return position, quat, np.concatenate([s_dot * (self.goal_position - self.start_position), s_dot * omega])


_ZERO_TWIST = np.zeros(6)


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

    in_target_frame = False

    def _select(self) -> None:
        """Row selection among [position; orientation], from the masks set by the subclass."""
        self._rows = np.flatnonzero(np.concatenate([self.position_mask, self.orientation_mask]))
        self._n_position = int(self.position_mask.sum())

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
        """Goal position [m] and rotation matrix."""
        return self.reference.goal_position, self.reference.goal_rotation

    def rows(self, robot: RobotKinematics, t: float) -> TaskRows:
        pose = robot.pose(self.frame)
        position_d, quat_d, twist_d = self.reference.at(t)
        full = np.empty(6)
        full[:3] = position_d - pose.position
        full[3:] = quaternion_error(quaternion(pose.rotation), quat_d)
        J = robot.jacobian(self.frame)
        if self.in_target_frame:  # error and Jacobian rows on the desired tool axes
            rotation_d = np.empty(9)
            mujoco.mju_quat2Mat(rotation_d, quat_d)
            rotation_d = rotation_d.reshape(3, 3)
            full[3:] = rotation_d.T @ full[3:]
            twist_d = np.concatenate([twist_d[:3], rotation_d.T @ twist_d[3:]])
            J = np.vstack([J[:3], rotation_d.T @ J[3:]])
        error = full[self._rows]
        rate = twist_d[self._rows] + self.gain * error  # feed-forward of the reference plus feedback
        k = self._n_position
        linear, angular = rate[:k], rate[k:]
        for part, limit in ((linear, self.max_speed), (angular, self.max_angular_speed)):
            norm = math.sqrt(float(part @ part))
            if norm > limit:
                part *= limit / norm
        return TaskRows(J[self._rows], rate, error)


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
        self.in_target_frame = spec.orientation_frame == "target"
        self._select()


class PositionTask(PoseTask):
    """Position of a frame [m] (masked components), rate capped at ``max_speed`` [m/s]."""

    def __init__(self, spec: PositionSpec, robot: RobotKinematics):
        super().__init__(spec, robot)
        self.position_mask = np.array(spec.mask, dtype=bool)
        self.orientation_mask = np.zeros(3, dtype=bool)
        self.max_speed = spec.max_speed
        self._select()


class OrientationTask(PoseTask):
    """Orientation of a frame (masked components of :func:`orientation_error`), capped at [rad/s]."""

    def __init__(self, spec: OrientationSpec, robot: RobotKinematics):
        super().__init__(spec, robot)
        self.position_mask = np.zeros(3, dtype=bool)
        self.orientation_mask = np.array(spec.mask, dtype=bool)
        self.max_angular_speed = spec.max_angular_speed
        self.in_target_frame = spec.orientation_frame == "target"
        self._select()
