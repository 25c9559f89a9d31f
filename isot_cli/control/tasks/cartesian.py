"""Cartesian tasks: paper Eq. 6 (position error and masked quaternion orientation error)."""

from __future__ import annotations

import mujoco
import numpy as np

from isot_cli.config.stack import CartesianSpec, OrientationSpec, PositionSpec
from isot_cli.control.kinematics import Configuration, RobotKinematics
from isot_cli.control.tasks.base import Task, TaskRows
from isot_cli.geometry import matrix_to_quat, quat_to_matrix
from isot_cli.kernels import kernels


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
    return quaternion_error(matrix_to_quat(rotation), matrix_to_quat(desired))


def minimum_jerk(s: float) -> float:
    """Flash & Hogan (1985) minimum-jerk time scaling on s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


class _Reference:
    """A pose reference that starts at the current state and moves to the target along a minimum-jerk path
    (straight line for the position, constant-axis rotation for the orientation); its twist is fed forward.
    What does not depend on time is computed when the motion is set."""

    def __init__(self) -> None:
        self._state = np.empty(kernels.REFERENCE_COLUMNS)  # state()'s buffer while the reference moves
        self.hold(np.zeros(3), np.eye(3), 0.0)

    @property
    def goal_rotation(self) -> np.ndarray:
        return self._goal_rotation

    def hold(self, position: np.ndarray, rotation: np.ndarray, t: float) -> None:
        self._set(np.array(position, dtype=float), matrix_to_quat(rotation), None, None, t, 0.0)

    def move(self, current: tuple[np.ndarray, np.ndarray], position, rotation, t: float, duration: float) -> None:
        start_position, start_quat = np.array(current[0], dtype=float), matrix_to_quat(current[1])
        self._set(
            start_position,
            start_quat,
            None if position is None else np.asarray(position, dtype=float),
            None if rotation is None else matrix_to_quat(rotation),
            t,
            max(duration, 0.0),
        )

    def _set(self, start_position, start_quat, goal_position, goal_quat, t: float, duration: float) -> None:
        self.start_position, self.start_quat = start_position, start_quat
        self.goal_position = start_position if goal_position is None else goal_position
        self.goal_quat = start_quat if goal_quat is None else goal_quat
        self.t0, self.duration = t, duration
        self._goal_rotation = quat_to_matrix(self.goal_quat)
        self._delta = np.empty(3)
        mujoco.mju_subQuat(self._delta, self.goal_quat, self.start_quat)  # axis * angle, in the start frame
        omega = np.empty(3)
        mujoco.mju_rotVecQuat(omega, self._delta, self.start_quat)  # the rotation axis is fixed: world = start
        self._displacement = self.goal_position - self.start_position
        self._twist = np.concatenate([self._displacement, omega])  # the twist per unit of ds/dt
        goal = [self.goal_position, self.goal_quat, self._goal_rotation.ravel(), _ZERO_TWIST]
        self._goal_state = np.concatenate(goal)  # the state() of a held reference

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Reference position [m], unit quaternion, its rotation matrix and base-frame twist [v; omega] ([m/s],
        [rad/s]) at ``t``."""
        if self.duration <= 0.0 or t >= self.t0 + self.duration:
            return self.goal_position, self.goal_quat, self._goal_rotation, _ZERO_TWIST
        u = (t - self.t0) / self.duration
        s = minimum_jerk(u)
        s_dot = 30.0 * u * u * (1.0 - u) * (1.0 - u) / self.duration
        quat = self.start_quat.copy()
        mujoco.mju_quatIntegrate(quat, self._delta, s)
        return self.start_position + s * self._displacement, quat, quat_to_matrix(quat), s_dot * self._twist

    def state(self, t: float) -> np.ndarray:
        """:meth:`at` packed as ``_kernels.pose_rows`` reads it: position, quaternion, rotation (row-major) and twist
        (valid until the next call)."""
        if self.duration <= 0.0 or t >= self.t0 + self.duration:
            return self._goal_state
        position, quat, rotation, twist = self.at(t)
        state = self._state
        state[:3], state[3:7], state[7:16], state[16:] = position, quat, rotation.ravel(), twist
        return state


_ZERO_TWIST = np.zeros(6)


class PoseTask(Task):
    """Shared machinery of the position, orientation and Cartesian tasks."""

    position_mask: np.ndarray
    orientation_mask: np.ndarray
    max_speed = np.inf
    max_angular_speed = np.inf

    def __init__(self, spec, robot: RobotKinematics):
        super().__init__(spec, robot)
        self.frame = robot.description.frame(spec.frame)
        self.reference = _Reference()
        self._quat = np.empty(4)  # the frame's orientation at the last rows

    in_target_frame = False

    def _select(self) -> None:
        """Row selection among [position; orientation], from the masks and the settings set by the subclass."""
        self._selected = np.concatenate([self.position_mask, self.orientation_mask]).astype(float)
        self._dim = int(self._selected.sum())
        self._settings = np.array([self.gain, self.max_speed, self.max_angular_speed, float(self.in_target_frame)])

    @property
    def dim(self) -> int:
        return self._dim

    def frames(self) -> tuple[str, ...]:
        return (self.frame,)

    def reset(self, config: Configuration, t: float) -> None:
        pose = config.pose(self.frame)
        self.reference.hold(pose.position, pose.rotation, t)

    def set_target(self, config: Configuration, t: float, position=None, rotation=None, duration: float = 0.0):
        """Move the reference from the pose at ``config`` to (``position`` [m], ``rotation``) in ``duration``
        [s]."""
        pose = config.pose(self.frame)
        self.reference.move((pose.position, pose.rotation), position, rotation, t, duration)

    @property
    def target(self) -> tuple[np.ndarray, np.ndarray]:
        """Goal position [m] and rotation matrix."""
        return self.reference.goal_position, self.reference.goal_rotation

    def rows(self, config: Configuration, t: float) -> TaskRows:
        """Compiled (``_kernels.pose_rows``, which states the rows): the masked error, its Jacobian rows and the
        capped rate."""
        pose = config.pose(self.frame)
        J, rate, error = np.empty((self._dim, config.n)), np.empty(self._dim), np.empty(self._dim)
        mujoco.mju_mat2Quat(self._quat, pose.rotation.reshape(9))
        kernels.pose_rows(
            pose.position,
            self._quat,
            config.jacobian(self.frame),
            self.reference.state(t),
            self._selected,
            self._settings,
            J,
            rate,
            error,
        )
        return TaskRows(J, rate, error)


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
