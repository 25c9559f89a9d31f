"""The HHC follower: a second person's non-dominant (left) arm following the paper's Section V instructions through
the same switching states as the robot, with its own perception (``perception/human.py``), its own decision rules
(``human_follower.transitions``) and human motor control: a reaction time drawn for every response (the release
included), minimum-jerk reaches whose durations scatter around Fitts' law, signal-dependent endpoint noise, pinch
placement noise, and a grip force that follows the felt load. Parameters:
:class:`~isot_cli.config.experiment.HumanFollowerSpec`; the model: ``docs/human_follower.md``."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.agents.follower import (
    MIN_LIFT,
    REOPEN_TIME,
    approach_opening,
    closed_on_nothing,
    closing_too_long,
    leader_wrist,
    lift_height,
    pregrasp_goal,
    seen_object,
    seen_position,
)
from isot_cli.agents.human_arm import HumanArm
from isot_cli.config.experiment import ExGaussian, HumanFollowerSpec, Latency, ObjectSpec, StateSpec
from isot_cli.control.tasks.cartesian import minimum_jerk
from isot_cli.perception.human import skin_friction

if TYPE_CHECKING:
    from isot_cli.control.monitor import LimitsMonitor

#: The hand counts as arrived when its reach has ended and it moves slower than this [m/s].
SETTLED_SPEED = 0.02
#: Start postures of the inverse kinematics besides the current one (left arm, [rad]): reaching forward low and
#: high, elbow bent.
READY_POSTURES = (np.array([0.8, 0.2, 0.5, 1.2, 0.5, 0.0, 0.0]), np.array([1.4, 0.3, 0.6, 0.6, 0.6, -0.5, 0.0]))
#: A reach keeps the arm's current configuration when inverse kinematics from it lands this close to the goal [m]: a
#: small move is made with a small joint motion, not by swinging the arm into another configuration.
IK_TOLERANCE = 0.002
#: When the approach point seen at the approach's end has moved this far from the one it aimed at, a corrective
#: submovement precedes the descent, at most MAX_CORRECTIONS times [m] (Meyer et al. 1988).
CORRECTION_DISTANCE, MAX_CORRECTIONS = 0.005, 2
#: Shortest reach [s].
MIN_DURATION = 0.2


def draw_latency(spec: Latency, rng: np.random.Generator) -> float:
    """One draw of a latency distribution [s], at least 0."""
    if isinstance(spec, ExGaussian):
        return max(rng.normal(spec.mu, spec.sigma) + rng.exponential(spec.tau), 0.0)
    return spec.median * math.exp(rng.normal(0.0, spec.sigma_log))


class HumanFollower:
    """The HHC :class:`~isot_cli.agents.follower.Follower` (as :class:`~isot_cli.agents.robot.RobotFollower`;
    without the robot's limits, limits monitor and grip-force task). Every draw comes from ``rng`` in the order of
    the trial's events, so a seed repeats a trial exactly."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        spec: HumanFollowerSpec,
        states: Mapping[str, StateSpec],
        obj: ObjectSpec,
        rng: np.random.Generator,
    ):
        """``spec``: the person (the task's ``human_follower``); ``states``: the task's states; ``obj``: its
        object."""
        self.model, self.data, self.states, self.obj, self.rng = model, data, states, obj, rng
        self.h = spec
        self.arm = HumanArm(model, C.HUMAN_FOLLOWER, C.FOLLOWER_ARM, tool="pinch")
        self.pinch = model.actuator(C.FOLLOWER_PINCH_ACTUATOR).id
        self.pinch_qpos = model.jnt_qposadr[model.joint(C.FOLLOWER_PINCH_JOINT).id]
        self.tool_site = self.arm.tool_site
        self.tactile_sensors = C.FOLLOWER_TACTILE_SENSORS
        self.limits: None = None  # the robot's Eq. 7 / Eq. 8 indices are not defined for a human arm
        self.monitor: LimitsMonitor | None = None
        self.aborted: str | None = None  # a person does not give up
        self.grip_log = (np.nan, np.nan)  # no grip-force task
        self.q_home = self.arm.q(data)
        self.home_tool = data.site_xpos[self.arm.tool_site].copy()
        self.arm.command(data, self.q_home)
        self._open()
        self.spec: StateSpec | None = None
        self.phase, self.phase_time = "", 0.0
        self.reach_start = self.reach_end = 0.0
        self.path = np.array([self.q_home, self.q_home])  # postures the current reach passes through [rad]
        self.pending: tuple | None = None  # the planned reach: (onset, _reach's arguments)
        self.open_at: float | None = None  # when the pinch opens: a release after its reaction time [s]
        self.goal: np.ndarray | None = None
        self.wrist_height: float | None = None
        self.lift_height: float | None = None  # the intended lift height, kept across regrasps [m]
        self.placement = 0.0  # pinch placement along the object's axis, drawn per grasp [m]
        self.feels_object = False  # both digits felt on the object at the last update
        self.corrections = 0  # corrective submovements of the current grasp approach
        self.grasp_point: np.ndarray | None = None
        self.axis = np.array([0.0, 0.0, 1.0])
        self.grip = self.h.grip_baseline  # per digit [N]
        self.skin_friction = skin_friction(model)
        self._set_grip_limit()
        self.qdot_command = np.zeros(len(self.q_home))

    # -- logged state ----------------------------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        return self.arm.q(self.data)

    @property
    def qdot(self) -> np.ndarray:
        return self.data.qvel[self.arm.dofs].copy()

    @property
    def wrist(self) -> np.ndarray:
        return self.data.site_xpos[self.arm.wrist_site].copy()

    # -- follower-side signals -------------------------------------------------------------------------------------
    def at_target(self) -> bool:
        if self.spec is None or self.spec.kind == "grasp" or self.pending is not None:
            return False
        return self._settled()

    def grasp_failed(self) -> bool:
        """The pinch has been closing for CLOSE_TIME and closed on nothing, or does not feel the object between
        both digits (it closed on another part)."""
        return closing_too_long(self.spec, self.phase, self.phase_time, self.data.time) and (
            closed_on_nothing(self.data.qpos[self.pinch_qpos], self.obj.width) or not self.feels_object
        )

    # -- timing ----------------------------------------------------------------------------------------------------
    def _seen_response(self) -> float:
        """Delay from a transition on a seen cue to the response's onset: a reaction time drawn for this response,
        less the visual delay already spent seeing the cue [s]."""
        return max(draw_latency(self.h.reaction_time, self.rng) - self.h.perception.visual_delay, 0.0)

    def _felt_response(self) -> float:
        """As :meth:`_seen_response` for the felt secure contact that starts the lift [s]."""
        return max(draw_latency(self.h.contact_latency, self.rng) - self.h.perception.tactile_delay, 0.0)

    # -- motor control ---------------------------------------------------------------------------------------------
    def _reach(
        self,
        position: np.ndarray | None,
        delay: float,
        axis: np.ndarray | None = None,
        q_goal: np.ndarray | None = None,
        keep_orientation: bool = False,
        over: bool = False,
    ) -> None:
        """Plan a reach with onset ``delay`` [s] from now: to ``position`` with the pinch closing across ``axis``
        (or in its current direction with ``keep_orientation``), or to the posture ``q_goal``. With ``over`` a hand
        below the goal rises to its height first and comes to it from the side, clear of what lies below it."""
        goal = None if position is None else np.asarray(position, float)
        self.pending = (self.data.time + delay, goal, axis, q_goal, keep_orientation, over)

    def _closing_axis(self) -> np.ndarray:
        return self.data.xmat[self.arm.axis_body].reshape(3, 3)[:, self.arm.axis_column].copy()

    def _launch(self) -> None:
        """Start the pending reach: endpoint noise with SD proportional to the distance, inverse kinematics that keeps
        the current arm configuration when it can, a straight hand path to the goal (the resting posture: a joint
        interpolation), and a duration drawn around Fitts' law."""
        assert self.pending is not None, "tick launches a planned reach"
        _, position, axis, q_goal, keep, over = self.pending
        self.pending = None
        h = self.h
        here = self.data.site_xpos[self.tool_site].copy()
        q = self.arm.q(self.data)
        if q_goal is None:
            distance = float(np.linalg.norm(position - here))
            noisy = position + self.rng.normal(0.0, h.endpoint_noise * distance, 3)
            orientation = dict(axis=self._closing_axis()) if keep else dict(perpendicular_to=axis)
            starts = (q, self.q_home, *READY_POSTURES)
            q_goal = self.arm.solve_best(
                self.data, noisy, starts, tolerance=IK_TOLERANCE, iterations=150, **orientation
            )
            path, distance = self._hand_path(q, q_goal, here, noisy, over)
        else:  # back to the resting posture
            path, distance = None, float(np.linalg.norm(self.home_tool - here))
        fitts = h.fitts_a + h.fitts_b * math.log2(distance / h.target_width + 1.0)
        duration = max(fitts * math.exp(self.rng.normal(0.0, h.movement_time_cv)), MIN_DURATION)
        self.path = np.array([q, q_goal]) if path is None else path
        self.reach_start, self.reach_end = self.data.time, self.data.time + duration

    def _hand_path(
        self, q: np.ndarray, q_goal: np.ndarray, here: np.ndarray, goal: np.ndarray, over: bool
    ) -> tuple[np.ndarray | None, float]:
        """Postures of a straight hand path to ``q_goal`` (None when it is not reachable: the reach then
        interpolates joints) and the path's length [m]; with ``over``, via the point above ``here`` at the goal's
        height when the goal is higher."""
        if over and goal[2] > here[2] + MIN_LIFT:
            above = np.array([here[0], here[1], goal[2]])
            via = self.arm.solve(self.data, above, axis=self._closing_axis(), q_start=q, iterations=150)
            rise = self.arm.straight_path(self.data, q, via)
            across = None if rise is None else self.arm.straight_path(self.data, via, q_goal)
            length = float(np.linalg.norm(above - here) + np.linalg.norm(goal - above))
            if rise is None or across is None:
                return None, length
            return np.vstack([rise, across[1:]]), length
        return self.arm.straight_path(self.data, q, q_goal), float(np.linalg.norm(goal - here))

    def _open(self) -> None:
        self.data.ctrl[self.pinch] = approach_opening(self.obj.width)

    def _close(self) -> None:
        self.data.ctrl[self.pinch] = 0.0

    def _holding(self) -> bool:
        kind = None if self.spec is None else self.spec.kind
        return (
            (kind == "grasp" and self.phase == "closing")
            or kind == "manipulate"
            or (kind == "release" and self.open_at is not None)
        )

    def _update_grip(self, signals: Mapping[str, float]) -> None:
        """Grip force per digit coupled to the felt load (Johansson & Westling 1984; Flanagan & Wing 1995):
        baseline + safety margin x load / (2 mu), mu the friction felt on contact, between the baseline and the
        strongest pinch. While holding, a grip losing a digit's contact is kept, not relaxed; open, the baseline."""
        h = self.h
        if not self._holding():
            self.grip = h.grip_baseline
        elif signals.get("grasp_established", 0.0) > 0.5 and math.isfinite(signals.get("load_force", math.nan)):
            load = signals["load_force"]
            self.grip = float(
                np.clip(
                    h.grip_baseline + h.grip_safety_margin * load / (2.0 * self.skin_friction),
                    h.grip_baseline,
                    h.max_grip,
                )
            )
        self._set_grip_limit()

    def _set_grip_limit(self) -> None:
        """The pinch actuator pulls both digits through a tendon: its force is the sum of the digits' [N]."""
        self.model.actuator_forcerange[self.pinch] = [-2.0 * self.grip, 2.0 * self.grip]

    # -- states ----------------------------------------------------------------------------------------------------
    def enter(self, name: str, signals: Mapping[str, float]) -> None:
        spec = self.states[name]
        self.spec, self.phase, self.phase_time = spec, "", self.data.time
        self.open_at = None
        if spec.kind == "home":
            self._open()
            self._reach(None, self._seen_response(), q_goal=self.q_home)
        elif spec.kind == "pregrasp":
            self._open()
            self.wrist_height, self.goal = pregrasp_goal(spec, leader_wrist(signals))
            self._reach(self.goal, self._seen_response(), self.axis)
        elif spec.kind == "grasp":
            self._open()
            seen = seen_object(signals)
            if seen is not None:
                self.axis = seen.axis
                self.placement = self.rng.normal(0.0, self.h.grasp_noise)
                self.grasp_point = seen.position + self.placement * self.axis
                self.goal = self.grasp_point + spec.approach_height * self.axis
                self._reach(self.goal, self._seen_response(), self.axis, over=True)
                self.phase, self.corrections = "approach", 0
            else:  # contact recovery: regrasp in place
                self.phase = "reopen"
        elif spec.kind == "manipulate":
            here = self.data.site_xpos[self.tool_site]
            if self.lift_height is None:
                self.lift_height = lift_height(spec, self.wrist_height, here[2])
            self.goal = np.array([here[0], here[1], max(self.lift_height, here[2])])
            self._reach(self.goal, self._felt_response(), keep_orientation=True)
        elif spec.kind == "release":  # the hand stays; the pinch opens after the reaction time
            self.open_at = self.data.time + self._seen_response()

    def update(self, signals: Mapping[str, float]) -> None:
        """State logic at the signal rate: grasp approach, descend onto the object as seen now, close; the grip."""
        t = self.data.time
        self._update_grip(signals)
        self.feels_object = signals.get("grasp_established", 0.0) > 0.5
        if self.spec is None or self.spec.kind != "grasp":
            return
        if self.phase == "reopen" and t - self.phase_time > REOPEN_TIME:
            self._close()
            self.phase, self.phase_time = "closing", t
        elif self.phase == "approach" and self.pending is not None:  # planned on the latest look before its onset
            seen = seen_position(signals)
            if seen is not None:
                self.grasp_point = seen + self.placement * self.axis
                self.goal = self.grasp_point + self.spec.approach_height * self.axis
                self.pending = (self.pending[0], self.goal, *self.pending[2:])
        elif self.phase == "approach" and self.pending is None and self._settled():
            seen = seen_position(signals)
            if seen is not None:  # a last look before the final approach
                self.grasp_point = seen + self.placement * self.axis
            assert self.grasp_point is not None and self.goal is not None, "set when the approach started"
            approach = self.grasp_point + self.spec.approach_height * self.axis
            if np.linalg.norm(approach - self.goal) > CORRECTION_DISTANCE and self.corrections < MAX_CORRECTIONS:
                self.goal = approach
                self._reach(self.goal, 0.0, keep_orientation=True)
                self.corrections += 1
            else:
                self.goal = self.grasp_point.copy()
                self._reach(self.goal, 0.0, keep_orientation=True)
                self.phase, self.phase_time = "descend", t
        elif self.phase == "descend" and self.pending is None and self._settled():
            self._close()
            self.phase, self.phase_time = "closing", t

    def _settled(self) -> bool:
        speed = float(np.linalg.norm(self.data.cvel[self.arm.axis_body][3:]))
        return self.data.time >= self.reach_end and speed < SETTLED_SPEED

    def tick(self) -> None:
        if self.pending is not None and self.data.time >= self.pending[0]:
            self._launch()
        if self.open_at is not None and self.data.time >= self.open_at:
            self._open()
            self.open_at = None
        duration = self.reach_end - self.reach_start
        s = minimum_jerk((self.data.time - self.reach_start) / duration) if duration > 0 else 1.0
        x = s * (len(self.path) - 1)
        i = min(int(x), len(self.path) - 2)
        target = self.path[i] + (x - i) * (self.path[i + 1] - self.path[i])
        self.qdot_command = (target - self.data.ctrl[self.arm.actuators]) / self.model.opt.timestep
        self.arm.command(self.data, target)
        mujoco.mj_step(self.model, self.data)
