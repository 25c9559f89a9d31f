"""A human arm in the simulation: servo targets, inverse kinematics of its grip, and its weld to a held object."""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np
import numpy.typing as npt

ARM_JOINT_NAMES = ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow", "pronation", "wrist_flex", "wrist_dev")


class ToolPose(NamedTuple):
    position: np.ndarray  #: the tool site, base frame [m]
    axis: np.ndarray  #: the tool axis (grip: the hand's y; pinch: its x), unit [-]


class HumanArm:
    """One arm of a person (``prefix``, ``side`` 'r' or 'l'); all angles [rad], positions in the base frame [m].

    ``tool`` is what inverse kinematics places: ``grip`` (the power grip, its axis = the hand's y, the held
    object's axis) or ``pinch`` (the fingertip pinch, its axis = the hand's x, the direction the pads close along).
    """

    def __init__(self, model: mujoco.MjModel, prefix: str, side: str, tool: str = "grip"):
        self.model = model
        names = [f"{prefix}{side}_{j}" for j in ARM_JOINT_NAMES]
        joints = [model.joint(n).id for n in names]
        self.qpos = np.array([model.jnt_qposadr[j] for j in joints])
        self.dofs = np.array([model.jnt_dofadr[j] for j in joints])
        self.lower, self.upper = model.jnt_range[joints, 0].copy(), model.jnt_range[joints, 1].copy()
        self.actuators = np.array([model.actuator(n).id for n in names])
        self.grip_site = model.site(f"{prefix}{side}_grip").id
        self.grip_body = model.body(f"{prefix}{side}_grip").id
        self.wrist_site = model.site(f"{prefix}{side}_wrist").id
        self.shoulder_site = model.site(f"{prefix}{side}_shoulder").id
        self.twist_actuator = model.actuator(f"{prefix}{side}_grip_twist").id
        self.twist_qpos = model.jnt_qposadr[model.joint(f"{prefix}{side}_grip_twist").id]
        hand = model.body(f"{prefix}{side}_hand").id
        self.tool_site, self.axis_body, self.axis_column = (
            (self.grip_site, self.grip_body, 1) if tool == "grip" else (model.site(f"{prefix}{side}_pinch").id, hand, 0)
        )
        self._gains = (
            model.actuator_gainprm[self.actuators, 0].copy(),
            model.actuator_biasprm[self.actuators, 1:3].copy(),
        )
        self.last_command: np.ndarray | None = None  #: the ``q`` of the last :meth:`command`
        self._scratch = mujoco.MjData(model)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def q(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.qpos].copy()

    def command(self, data: mujoco.MjData, q: np.ndarray) -> None:
        """Servo the arm's joints to ``q`` [rad] (clipped to their ranges); ``last_command`` keeps ``q`` itself."""
        data.ctrl[self.actuators] = np.minimum(np.maximum(q, self.lower), self.upper)  # np.clip's wrapper costs more
        self.last_command = q

    def set_stiffness(self, scale: float) -> None:
        """Scale the arm's servo stiffness and damping (1 = the model's; a yielding arm uses ~0.05)."""
        kp, bias = self._gains
        self.model.actuator_gainprm[self.actuators, 0] = scale * kp
        self.model.actuator_biasprm[self.actuators, 1:3] = scale * bias

    def grip_axis(self, data: mujoco.MjData) -> np.ndarray:
        """The twist axis of the grip (the held object's axis) in the base frame."""
        return data.xmat[self.grip_body].reshape(3, 3)[:, 1].copy()

    def solve(
        self,
        data: mujoco.MjData,
        position: np.ndarray,
        axis: npt.ArrayLike | None = None,
        q_start: np.ndarray | None = None,
        iterations: int = 80,
        damping: float = 0.05,
        perpendicular_to: np.ndarray | None = None,
    ) -> np.ndarray:
        r"""Joint angles that put the tool at ``position`` with its axis along ``axis`` (damped least
        squares, :math:`\Delta q = J^T (J J^T + \lambda^2 I)^{-1} e`, on a scratch copy of ``data``). With
        ``perpendicular_to`` instead, the tool axis is only kept at right angles to that direction (a pinch closing
        across an object's axis)."""
        scratch = self._scratch
        scratch.qpos[:] = data.qpos
        if q_start is not None:
            scratch.qpos[self.qpos] = q_start
        target_axis = None if axis is None else np.asarray(axis, float) / np.linalg.norm(axis)
        for _ in range(iterations):
            mujoco.mj_kinematics(self.model, scratch)
            mujoco.mj_comPos(self.model, scratch)
            error = [np.asarray(position) - scratch.site_xpos[self.tool_site]]
            mujoco.mj_jacSite(self.model, scratch, self._jacp, self._jacr, self.tool_site)
            rows = [self._jacp[:, self.dofs]]
            if target_axis is not None:  # d(axis)/dt = omega x axis = -S(axis) J_r qdot
                current = scratch.xmat[self.axis_body].reshape(3, 3)[:, self.axis_column]
                error.append(target_axis - current)
                rows.append(-_skew(current) @ self._jacr[:, self.dofs])
            if perpendicular_to is not None:  # d(a . x)/dt = omega . (x cross a)
                current = scratch.xmat[self.axis_body].reshape(3, 3)[:, self.axis_column]
                error.append(np.array([-float(current @ perpendicular_to)]))
                rows.append((np.cross(current, perpendicular_to) @ self._jacr[:, self.dofs])[None, :])
            e = np.concatenate(error)
            J = np.vstack(rows)
            step = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(len(e)), e)
            scratch.qpos[self.qpos] = np.clip(scratch.qpos[self.qpos] + step, self.lower, self.upper)
            if np.linalg.norm(e) < 1e-5:
                break
        return scratch.qpos[self.qpos].copy()

    def tool_pose(self, data: mujoco.MjData, q: np.ndarray) -> ToolPose:
        """The tool's pose with the arm at ``q`` (the rest of the body as in ``data``)."""
        scratch = self._scratch
        scratch.qpos[:] = data.qpos
        scratch.qpos[self.qpos] = q
        mujoco.mj_kinematics(self.model, scratch)
        return ToolPose(
            scratch.site_xpos[self.tool_site].copy(),
            scratch.xmat[self.axis_body].reshape(3, 3)[:, self.axis_column].copy(),
        )

    def straight_path(
        self,
        data: mujoco.MjData,
        q_start: np.ndarray,
        q_end: np.ndarray,
        spacing: float = 0.02,
        tolerance: float = 0.005,
    ) -> np.ndarray | None:
        """Postures that carry the tool along the straight line from its pose at ``q_start`` to its pose at
        ``q_end``, its axis turning uniformly (slerp), one every ``spacing`` [m] at most, each solved from the one
        before: hand paths of reaching are about straight (Morasso 1981; Flash & Hogan 1985). None when a waypoint
        cannot be reached within ``tolerance`` [m]."""
        start, end = self.tool_pose(data, q_start), self.tool_pose(data, q_end)
        steps = max(1, math.ceil(float(np.linalg.norm(end.position - start.position)) / spacing))
        angle = math.acos(float(np.clip(start.axis @ end.axis, -1.0, 1.0)))
        path = [np.asarray(q_start, float)]
        for j in range(1, steps + 1):
            u = j / steps
            position = start.position + u * (end.position - start.position)
            axis = (
                start.axis
                if angle < 1e-6
                else (math.sin((1 - u) * angle) * start.axis + math.sin(u * angle) * end.axis) / math.sin(angle)
            )
            q = self.solve(data, position, axis=axis, q_start=path[-1], iterations=40)
            if np.linalg.norm(self.tool_pose(data, q).position - position) > tolerance:
                return None
            path.append(q)
        return np.array(path)

    def solve_best(
        self, data: mujoco.MjData, position: np.ndarray, starts, tolerance: float = 0.0, **kwargs
    ) -> np.ndarray:
        """:meth:`solve` from several start postures (damped least squares gets caught on joint limits): the first
        solution within ``tolerance`` [m] of ``position``, else the one with the smallest tool position error."""
        best, best_error = None, np.inf
        for start in starts:
            q = self.solve(data, position, q_start=start, **kwargs)
            self._scratch.qpos[self.qpos] = q
            mujoco.mj_kinematics(self.model, self._scratch)
            error = float(np.linalg.norm(self._scratch.site_xpos[self.tool_site] - position))
            if error < best_error:
                best, best_error = q, error
            if error <= tolerance:
                break
        assert best is not None, "at least one start, each with a finite error"
        return best


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class Weld:
    """A weld equality switched on and off at run time, its relative pose taken when it closes."""

    def __init__(self, model: mujoco.MjModel, name: str):
        self.eq = model.equality(name).id
        self.body1, self.body2 = int(model.eq_obj1id[self.eq]), int(model.eq_obj2id[self.eq])

    def active(self, data: mujoco.MjData) -> bool:
        return bool(data.eq_active[self.eq])

    def close(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Hold body2 where it is now relative to body1: anchor at body2's origin, relpose from the current poses
        (MuJoCo's eq_data: anchor in body2 [3], anchor in body1 [3], orientation of body2 in body1 [4])."""
        p1, p2 = data.xpos[self.body1], data.xpos[self.body2]
        inverse1 = np.empty(4)
        mujoco.mju_negQuat(inverse1, data.xquat[self.body1])
        eq = model.eq_data[self.eq]
        eq[0:3] = 0.0
        mujoco.mju_rotVecQuat(eq[3:6], p2 - p1, inverse1)
        mujoco.mju_mulQuat(eq[6:10], inverse1, data.xquat[self.body2])
        eq[11] = 0.0  # explicit relpose, not the qpos0 one
        data.eq_active[self.eq] = 1

    def open(self, data: mujoco.MjData) -> None:
        data.eq_active[self.eq] = 0
