"""The leader's script (paper Section V): grip the object at its base, hold it up, wait for the follower's grasp and
lift, act on the object (screw / pull), show an open palm, return home. Every motion is a minimum-jerk
interpolation in joint space (Flash & Hogan 1985) between inverse-kinematics poses."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.agents.human_arm import HumanArm, Weld
from isot_cli.config.experiment import LeaderSpec, ObjectSpec, PullAction, ScrewAction
from isot_cli.control.tasks.cartesian import minimum_jerk
from isot_cli.errors import IsotError

#: How often the leader updates its arm while yielding to the follower or pulling [s] (visuomotor update).
FOLLOW_PERIOD = 0.005
#: The object counts as at rest when its speed stays below this for REST_TIME [m/s], [s].
REST_SPEED, REST_TIME = 0.01, 0.3
#: Servo stiffness scale of the leader's arm while it goes along with the follower's lift [-].
YIELDING = 0.05
#: The leader acts once the follower has lifted the object by this much and it is at rest [m]: a rise above the
#: lowest height since the follower took hold (the yielding arm lets the object sink before the follower lifts).
LIFT_SEEN = 0.02
#: While going along with the follower, the leader takes the object back (stiff again) and presents it at the
#: hold-up pose once the follower has let go of it this long: a failed grasp. Longer than the robot's 0.3 s
#: re-seat of a grasp, so that the leader does not move the object under closing fingers [s].
LET_GO_TIME = 0.5


class LeaderDraw(NamedTuple):
    """The leader's trial-to-trial variation (drawn once per trial, shared by the paired conditions)."""

    time_scale: tuple[float, ...]  #: multiplies each phase duration
    hold_offset: np.ndarray  #: added to the hold-up position [m]


def draw_leader(spec: LeaderSpec, rng: np.random.Generator) -> LeaderDraw:
    scales = tuple(float(max(0.5, 1.0 + rng.normal(0.0, spec.variability.timing_sd))) for _ in range(6))
    offset = rng.normal(0.0, spec.variability.position_sd, size=3)
    return LeaderDraw(scales, offset)


def _thread_spin_qpos(model: mujoco.MjModel) -> int:
    """qpos address of the rotation that a screw action drives: joint2 of the scene's thread equality."""
    try:
        eq = model.equality(C.THREAD_EQUALITY).id
    except KeyError:
        raise IsotError(f"a screw action needs a scene with a {C.THREAD_EQUALITY!r} joint equality") from None
    return int(model.jnt_qposadr[model.eq_obj2id[eq]])


class _Move:
    def __init__(self, start: np.ndarray, goal: np.ndarray, t0: float, duration: float):
        self.start, self.goal, self.t0, self.duration = start, goal, t0, duration
        self._travel = goal - start
        self.final = start + minimum_jerk(1.0) * self._travel  #: what :meth:`at` gives once the move is over

    def at(self, t: float) -> np.ndarray:
        s = (t - self.t0) / self.duration
        return self.final if s >= 1.0 else self.start + minimum_jerk(s) * self._travel

    def done(self, t: float) -> bool:
        return t >= self.t0 + self.duration


class Leader:
    """Drives the leader's active arm; ``phase`` names what it is doing ("rest", "reach", "lift", "wait",
    "follow", "act", "palm", "return", "done")."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, spec: LeaderSpec, obj: ObjectSpec, draw: LeaderDraw):
        self.model, self.spec, self.obj, self.draw = model, spec, obj, draw
        self.arm = HumanArm(model, C.LEADER, spec.side)
        self.weld = Weld(model, C.LEADER_GRIP_WELD)
        self.body = model.body(obj.body).id
        self.base_site = model.site(obj.base_site).id
        self.q_home = self.arm.q(data)
        self.wrist_home = data.site_xpos[self.arm.wrist_site].copy()
        self.phase = "rest"
        self.move: _Move | None = None
        self.phase_start = 0.0
        self.rest_since: float | None = None
        self.lifted_by_follower = False
        self.action_start_value = 0.0
        self.action_done = False
        self.next_follow = 0.0
        self.follow_low_z = np.inf
        self.let_go_since: float | None = None
        self.hold_target = np.zeros(3)  #: where the object's base is held up [m], set when it is gripped
        self.action_q = self.q_home
        self.pull_start = np.zeros(3)
        self.spin_qpos = _thread_spin_qpos(model) if isinstance(spec.action, ScrewAction) else None
        self.arm.command(data, self.q_home)
        data.ctrl[self.arm.twist_actuator] = 0.0

    # -- helpers ------------------------------------------------------------------------------------------------
    def _duration(self, index: int, base: float) -> float:
        return base * self.draw.time_scale[index]

    def _go(self, data: mujoco.MjData, goal_q: np.ndarray, duration: float, phase: str) -> None:
        self.move = _Move(self.arm.q(data), goal_q, data.time, duration)
        self.phase, self.phase_start = phase, data.time

    def _move_done(self, t: float) -> bool:
        """The current joint move has ended (the phases that wait on one, reach, lift, palm and return, start
        with :meth:`_go`)."""
        assert self.move is not None, f"phase {self.phase!r} has no move"
        return self.move.done(t)

    def _grip_target(self, data: mujoco.MjData) -> np.ndarray:
        return data.site_xpos[self.base_site].copy()

    @property
    def holding(self) -> bool:
        return self.phase in ("lift", "wait", "follow", "act")

    def progress(self, data: mujoco.MjData) -> float:
        """Fraction of the action done: nut turns for a screw, hand travel for a pull (0..1)."""
        action = self.spec.action
        if self.phase in ("palm", "return", "done"):
            return 1.0
        if self.phase != "act":
            return 0.0
        if isinstance(action, ScrewAction):
            turned = abs(data.qpos[self.spin_qpos] - self.action_start_value) / (2 * np.pi)
            return min(turned / action.turns, 1.0)
        return min((data.time - self.phase_start) / action.duration, 1.0)

    # -- the script ---------------------------------------------------------------------------------------------
    def step(self, data: mujoco.MjData, follower_grasping: bool) -> None:
        """Advance the script at time ``data.time``; ``follower_grasping``: what the leader sees of the
        follower's grasp (both fingers on the object)."""
        t = data.time
        spec = self.spec
        if self.move is not None:
            target = self.move.at(t)
            if target is not self.move.final or self.arm.last_command is not target:  # not already held there
                self.arm.command(data, target)
        if self.phase == "rest" and t >= spec.start_delay * self.draw.time_scale[0]:
            goal = self.arm.solve(data, self._grip_target(data), axis=[0.0, 0.0, 1.0], q_start=self.q_home)
            self._go(data, goal, self._duration(1, spec.reach_time), "reach")
        elif self.phase == "reach" and self._move_done(t):
            self.weld.close(self.model, data)
            self.hold_target = self._grip_target(data) + np.array([*spec.hold_offset, spec.hold_height])
            self._present(data, self._duration(2, spec.lift_time))
        elif self.phase == "lift" and self._move_done(t):
            self.phase, self.phase_start = "wait", t
        elif self.phase == "wait" and follower_grasping:
            self.phase, self.phase_start, self.rest_since, self.let_go_since = "follow", t, None, None
            self.arm.set_stiffness(YIELDING)
            self.follow_low_z = min(self.follow_low_z, float(data.xpos[self.body][2]))
        elif self.phase == "follow" and self._let_go(t, follower_grasping):
            self.arm.set_stiffness(1.0)  # take it back and hold it up again until the follower grasps again
            self.follow_low_z = np.inf
            self._present(data, self._duration(2, spec.lift_time))
        elif self.phase == "follow":
            self._follow(data)
            speed = np.linalg.norm(data.cvel[self.body][3:])
            self.follow_low_z = min(self.follow_low_z, float(data.xpos[self.body][2]))
            risen = data.xpos[self.body][2] > self.follow_low_z + LIFT_SEEN
            if speed < REST_SPEED and risen:
                self.rest_since = self.rest_since if self.rest_since is not None else t
                if t - self.rest_since >= REST_TIME + spec.action_delay:
                    self._start_action(data)
            else:
                self.rest_since = None
        elif self.phase == "act":
            self._act(data)
        elif self.phase == "palm" and self._move_done(t) and t - self.phase_start >= self._duration(4, spec.palm_time):
            self._go(data, self.q_home, self._duration(5, spec.home_time), "return")
        elif self.phase == "return" and self._move_done(t):
            self.phase = "done"

    def _present(self, data: mujoco.MjData, duration: float) -> None:
        """Hold the object up at the hold-up pose (where it was gripped, plus ``hold_offset``, ``hold_height`` and
        this trial's offset), reached in ``duration`` [s]."""
        hold = self.hold_target + self.draw.hold_offset
        goal = self.arm.solve(data, hold, axis=[0.0, 0.0, 1.0])
        self._go(data, goal, duration, "lift")

    def _let_go(self, t: float, follower_grasping: bool) -> bool:
        """The follower has not been grasping for LET_GO_TIME (a dropped object, a regrasp)."""
        if follower_grasping:
            self.let_go_since = None
            return False
        self.let_go_since = t if self.let_go_since is None else self.let_go_since
        return t - self.let_go_since >= LET_GO_TIME

    def _follow(self, data: mujoco.MjData) -> None:
        """Go along with the follower moving the object: the arm yields (its servo targets are reset to where it
        is every FOLLOW_PERIOD, so it carries no load but its own) - a compliant human partner."""
        if data.time < self.next_follow:
            return
        self.next_follow = data.time + FOLLOW_PERIOD
        self.move = None
        self.arm.command(data, self.arm.q(data))

    def _start_action(self, data: mujoco.MjData) -> None:
        self.phase, self.phase_start = "act", data.time
        self.arm.set_stiffness(1.0)
        self.action_q = self.arm.q(data)  # the arm holds this posture while the fingers or the hand act
        self.arm.command(data, self.action_q)
        self.pull_start = data.site_xpos[self.arm.grip_site].copy()
        action = self.spec.action
        if isinstance(action, ScrewAction):
            self.action_start_value = float(data.qpos[self.spin_qpos])
            self.model.actuator_forcerange[self.arm.twist_actuator] = [-action.torque, action.torque]
            data.ctrl[self.arm.twist_actuator] = -action.speed  # clockwise seen from above: tighten

    def _act(self, data: mujoco.MjData) -> None:
        action, spec = self.spec.action, self.spec
        if isinstance(action, PullAction) and data.time >= self.next_follow:
            self.next_follow = data.time + FOLLOW_PERIOD
            s = minimum_jerk((data.time - self.phase_start) / action.duration)
            target = self.pull_start + np.array([0.0, 0.0, -action.distance * s])
            self.action_q = self.arm.solve(
                data, target, axis=self.arm.grip_axis(data), q_start=self.action_q, iterations=10
            )
            self.arm.command(data, self.action_q)
        done = self.progress(data) >= 1.0 or data.time - self.phase_start > 20.0
        if done:
            data.ctrl[self.arm.twist_actuator] = 0.0
            self.weld.open(data)
            shoulder = data.site_xpos[self.arm.shoulder_site]
            towards_robot = -shoulder[:2] / np.linalg.norm(shoulder[:2])
            palm = shoulder + np.array([*(0.22 * towards_robot), 0.05])
            goal = self.arm.solve(data, palm, axis=[0.0, 0.0, 1.0])
            self._go(data, goal, self._duration(3, spec.palm_move_time), "palm")
