"""The HRC follower: the Panda under the compiled stacks, one per switching state (Algorithm 1)."""

from __future__ import annotations

import collections
from collections.abc import Callable, Mapping, Sequence

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.agents.follower import (
    EE_TASK,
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
from isot_cli.config.experiment import ObjectSpec, StateSpec, TaskFile
from isot_cli.control.compiler import CompiledStack
from isot_cli.control.controller import StackController
from isot_cli.control.grip import PadForce
from isot_cli.control.kinematics import JointLimits, RobotKinematics
from isot_cli.control.loop import ControlLoop
from isot_cli.control.monitor import LimitsMonitor
from isot_cli.control.tasks.base import Task
from isot_cli.control.tasks.cartesian import PoseTask
from isot_cli.control.tasks.posture import PostureTask
from isot_cli.models.humans import HumanCapsules

#: The hand counts as at its target within these [m], and the posture within [rad].
POSITION_TOLERANCE = 0.01
POSTURE_TOLERANCE = 0.05
#: After its reference has ended, a hand that moved less than SETTLED_DISTANCE over the last SETTLED_TIME is at
#: its target too: as close as its stack lets it get to a goal out of reach (a goal made from a noisy wrist
#: estimate) [m], [s].
SETTLED_DISTANCE = 0.002
SETTLED_TIME = 0.5
#: A pregrasp hand re-aims when the leader's wrist, the median of its estimates over the last REAIM_WINDOW, lies
#: this far from the wrist its goal was made from (the goal's height moves height_factor times as far) [m], [s]; the
#: move takes this share of the state's move_time [-].
REAIM_DISTANCE = 0.02
REAIM_WINDOW = 1.0
REAIM_SHARE = 0.5
#: The two pads' contact forces, measured on the simulator's state (the grip-force task's input).
PadForces = Callable[[mujoco.MjData], Sequence[PadForce]]
#: The net force the pads exert on the object, base frame [N] (the force tasks' chi_f).
HandForce = Callable[[mujoco.MjData], np.ndarray]
#: A grasp outside the friction cone this long after closing is re-seated once, its fingers opened to the
#: object's half width plus RESEAT_CLEARANCE for REOPEN_TIME [s], [m].
SETTLE_TIME = 0.5
RESEAT_CLEARANCE = 0.004
#: The grasp's descent from the approach point onto the grasp point takes this share of the state's move_time [-].
DESCENT_SHARE = 0.8


class RobotFollower:
    """The HRC :class:`~isot_cli.agents.follower.Follower`: enters states (activates their stack, sets the hand's
    target and the gripper), ticks the control loop, and reports the follower-side signals (``at_target``,
    ``grasp_failed``)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        states: Mapping[str, StateSpec],
        obj: ObjectSpec,
        stacks: Mapping[str, CompiledStack],
        robot: RobotKinematics,
        *,
        horizon: float,
        contact_force: float,
        mu: float = np.inf,
        pad_forces: PadForces | None = None,
        hand_force: HandForce | None = None,
    ):
        """``states``: the task's states; ``obj``: its object; ``horizon``: the trial's timeout, the length of the
        limits monitor's record [s]; ``contact_force``: a pad touches above this [N] (``perception.tactile``);
        ``mu``: the friction coefficient of the grasp's friction-cone guard (:func:`friction_threshold`).
        ``pad_forces(data)`` measures the two pads' contact forces for the stacks' grip-force task: the tactile
        estimate, or the oracle's; ``hand_force(data)`` the net force they exert on the object, base frame [N], for
        the stacks' force tasks (:class:`~isot_cli.control.tasks.force.ForceTask`)."""
        self.model, self.data, self.states, self.obj, self.stacks, self.robot = model, data, states, obj, stacks, robot
        self.controller = StackController(robot, model.opt.timestep)
        self.loop = ControlLoop(model, data, self.controller, HumanCapsules(model))
        self.monitor = self.loop.monitor = LimitsMonitor(
            robot.limits, int(round(horizon / model.opt.timestep)) + 1, model.opt.timestep, robot.joints
        )
        arm = robot.description
        self.gripper = model.actuator(arm.gripper_actuator).id
        self.gripper_open = arm.gripper_open
        self.finger = model.jnt_qposadr[model.joint(arm.finger_joints[0]).id]
        self.hand = model.body(arm.flange).id
        self.tool_frame = arm.tool_frame
        self.tool_site = model.site(arm.tool_frame).id
        self.tactile_sensors = C.TACTILE_SENSORS
        self.spec: StateSpec | None = None
        self.goal: np.ndarray | None = None
        self.phase = ""
        self.phase_time = 0.0
        self.wrist_height: float | None = None  # Z_w when the pregrasp started
        self.reseated = False
        self.mu = mu
        self.grasp_point: np.ndarray | None = None
        self.pad_forces = pad_forces
        self.hand_force = hand_force
        self.contact_force = contact_force
        self.grip_log = (np.nan, np.nan)  # f_d, f_n of the grip-force task [N]
        self.grasps = 0  # grasps of a localized object so far
        self.recoveries = 0  # contact recoveries (regrasps in place) so far
        self.lift_goal: np.ndarray | None = None  # where manipulate lifts the object to, per grasp [m]
        self.withdrawals = 0  # returns from pregrasp to home without the object
        self.aborted: str | None = None  #: why the follower gave up (the trial's failure), once it has
        self._recent: collections.deque[tuple[float, np.ndarray]] = collections.deque()  # (t, hand position)
        self._wrists: collections.deque[tuple[float, np.ndarray]] = collections.deque()  # (t, wrist estimate)
        self.aimed_wrist: np.ndarray | None = None  # the wrist estimate the pregrasp goal was made from

    # -- logged state ----------------------------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        return self.loop.q.copy()

    @property
    def qdot(self) -> np.ndarray:
        return self.loop.qdot.copy()

    @property
    def qdot_command(self) -> np.ndarray:
        return self.loop.qdot_command.copy()

    @property
    def limits(self) -> JointLimits:
        return self.robot.limits

    # -- follower-side signals -------------------------------------------------------------------------------------
    @property
    def wrist(self) -> np.ndarray:
        """The follower's wrist: the hand (flange) frame origin [m]."""
        return self.data.xpos[self.hand].copy()

    def at_target(self) -> bool:
        stack = self.controller.active
        if self.spec is None or stack is None:
            return False
        if self.spec.kind == "home":
            task = next(iter(stack.tasks.values()))
            return (
                isinstance(task, PostureTask) and float(np.abs(self.loop.q - task.q_target).max()) < POSTURE_TOLERANCE
            )
        return self.spec.kind != "grasp" and self._reach(_ee(stack)) is not None

    def _reach(self, task: PoseTask) -> str | None:
        """Once the hand's reference has ended: ``"arrived"`` at the goal, ``"stalled"`` when it has settled away
        from it (as close as its stack lets it get); None while it is still on its way."""
        t = self.data.time
        if t < task.reference.t0 + task.reference.duration:
            return None
        position = self.loop.configuration().pose(task.frame).position
        if float(np.linalg.norm(position - self.goal)) < POSITION_TOLERANCE:
            return "arrived"
        return "stalled" if self._settled(t, position) else None

    def _settled(self, t: float, position: np.ndarray) -> bool:
        """The hand has moved less than SETTLED_DISTANCE over the last SETTLED_TIME (one sample per call)."""
        recent = self._recent
        recent.append((t, position.copy()))
        while recent and recent[0][0] < t - SETTLED_TIME - 1e-9:
            recent.popleft()
        if t - recent[0][0] < SETTLED_TIME - 0.02:
            return False
        points = np.array([p for _, p in recent])
        return float(np.linalg.norm(points - position, axis=1).max()) < SETTLED_DISTANCE

    def grasp_failed(self) -> bool:
        """The fingers have been closing for CLOSE_TIME and closed on nothing, or the hand stalled on its way to
        the approach point (a joint limit, the human-distance constraint): re-aim from the pregrasp."""
        if self.phase == "stalled":
            return True
        return closing_too_long(self.spec, self.phase, self.phase_time, self.data.time) and closed_on_nothing(
            self.data.qpos[self.finger], self.obj.width
        )

    # -- states ----------------------------------------------------------------------------------------------------
    def enter(self, name: str, signals: Mapping[str, float]) -> None:
        spec = self.states[name]
        self._count_attempt(self.spec, spec, signals)
        self.spec, self.phase, self.phase_time = spec, "", self.data.time
        self.reseated = False
        self._recent.clear()
        stack = self.stacks[spec.stack]
        config = self.loop.configuration()
        self.controller.activate(stack, config, self.data.time)
        ee = stack.tasks.get(EE_TASK)
        tcp = config.pose(self.tool_frame)
        rotation = tcp.rotation
        if spec.kind == "home":
            self._grip(self.gripper_open)
            self.goal = None
        elif spec.kind == "pregrasp":
            self._grip(self.gripper_open)
            self.aimed_wrist = leader_wrist(signals)
            self.wrist_height, self.goal = pregrasp_goal(spec, self.aimed_wrist)
            self._wrists.clear()
            self._move(ee, self.goal, rotation, spec.move_time)
        elif spec.kind == "grasp":
            seen = seen_object(signals)
            if seen is not None:  # approach along the object's axis
                self._grip(approach_opening(self.obj.width))
                self.lift_goal, self.recoveries = None, 0  # a fresh grasp
                self.grasp_point = seen.position
                self.goal = self.grasp_point + spec.approach_height * seen.axis
                self._move(ee, self.goal, _along(rotation, seen.axis), spec.move_time)
                self.phase = "approach"
            else:  # contact recovery: the object slips in the hand - hold the pose and squeeze harder, in place
                self.goal = tcp.position.copy()
                self._grip(min(float(self.data.ctrl[self.gripper]), self._closed()))
                self.phase, self.reseated = "closing", True
                self.recoveries += 1
        elif spec.kind == "manipulate":
            if self.lift_goal is None:  # the first lift of this grasp (a contact recovery keeps its goal)
                self.lift_goal = np.array([*tcp.position[:2], lift_height(spec, self.wrist_height, tcp.position[2])])
            self.goal = self.lift_goal
            self._move(ee, self.goal, rotation, spec.move_time)
        elif spec.kind == "release":
            self._grip(self.gripper_open)
            self.goal = tcp.position.copy()

    def update(self, signals: Mapping[str, float]) -> None:
        """State logic at the signal rate (pregrasp: re-aim over the leader's wrist as its estimate settles; grasp:
        approach, descend, close; once the object sits between both pads, re-seat the grasp once if it is outside
        the friction cone)."""
        if self.spec is not None and self.spec.kind == "pregrasp":
            self._reaim(signals)
        if self.spec is None or self.spec.kind != "grasp":
            return
        stack = self.controller.active
        assert stack is not None, "a state has been entered: its stack is active"
        t, ee = self.data.time, _ee(stack)
        if self.phase == "reopen" and t - self.phase_time > REOPEN_TIME:
            self._grip(self._closed())
            self.phase, self.phase_time = "closing", t
        elif self.phase == "approach":
            reach = self._reach(ee)
            if reach == "stalled":  # grasp_failed: re-aim from the pregrasp
                self.phase, self.phase_time = "stalled", t
            elif reach == "arrived":
                assert self.grasp_point is not None, "set with the approach"
                self.goal = self.grasp_point.copy()
                self._move(ee, self.goal, None, DESCENT_SHARE * self.spec.move_time)
                self.phase, self.phase_time = "descend", t
        elif self.phase == "descend" and self._reach(ee) == "arrived":
            self._grip(self._closed())
            self.phase, self.phase_time = "closing", t
        elif (
            self.phase == "closing"
            and not self.reseated
            and t - self.phase_time > SETTLE_TIME
            and signals["grasp_established"] > 0.5
            and not signals["slip_ratio"] < self.mu
        ):
            # the closing fingers locked in shear against the leader's hold: let go briefly and close again
            self._grip(0.5 * self.obj.width + RESEAT_CLEARANCE)
            self.phase, self.phase_time, self.reseated = "reopen", t, True

    def tick(self) -> None:
        """The grip-force task (in manipulate, and in a grasp while closing, once both pads touch), the force tasks'
        measurement, then the control tick."""
        grip = self.controller.active.grip if self.controller.active is not None else None
        if (
            grip is not None
            and self.pad_forces is not None
            and self.spec is not None  # set with the active stack
            and (self.spec.kind == "manipulate" or self.phase == "closing")
        ):
            pads = self.pad_forces(self.data)
            if all(p.normal > self.contact_force for p in pads):  # chi_f acts once both pads touch
                command = grip.command(
                    float(self.data.ctrl[self.gripper]), pads, self.model.opt.timestep, self.recoveries
                )
                self._grip(command.opening)
                self.grip_log = (command.desired, command.normal)
        if self.controller.active is not None and self.controller.active.force_tasks:
            assert self.hand_force is not None, "a stack with a force task runs with the hand's force measured"
            force = self.hand_force(self.data)
            for task in self.controller.active.force_tasks:
                task.measure(force, self.data.time)
        self.loop.tick()

    def _count_attempt(self, previous: StateSpec | None, spec: StateSpec, signals: Mapping[str, float]) -> None:
        """Give up (``aborted``) after the grasp state's ``retries`` failed grasps of a localized object, or the
        pregrasp state's ``retries`` withdrawals without finding it."""
        if spec.kind == "grasp" and seen_position(signals) is not None:
            self.grasps += 1
            if self.grasps > spec.retries + 1:
                self.aborted = f"gave up: {self.grasps - 1} grasps of the localized object failed"
        elif spec.kind == "home" and previous is not None and previous.kind == "pregrasp":
            self.withdrawals += 1
            pregrasp = next(s for s in self.states.values() if s.kind == "pregrasp")
            if self.withdrawals > pregrasp.retries:
                self.aborted = f"gave up: {self.withdrawals} withdrawals without finding the object"

    # -- helpers ---------------------------------------------------------------------------------------------------
    def _closed(self) -> float:
        """The finger opening commanded to close on the object: half its width less the state's squeeze [m]."""
        assert self.spec is not None, "only within a state"
        return max(0.5 * self.obj.width - self.spec.squeeze, 0.0)

    def _grip(self, opening: float) -> None:
        self.data.ctrl[self.gripper] = opening

    def _move(self, task: Task | None, position: np.ndarray, rotation: np.ndarray | None, duration: float) -> None:
        assert isinstance(task, PoseTask), "the states that move the hand have a pose task 'ee'"
        self._recent.clear()  # a new move: the hand settles anew
        task.set_target(
            self.loop.configuration(), self.data.time, position=position, rotation=rotation, duration=duration
        )

    def _reaim(self, signals: Mapping[str, float]) -> None:
        """Once the hand has reached its pregrasp goal, move it again when the leader's wrist has moved more than
        REAIM_DISTANCE from the estimate the goal was made from (that estimate was off, or the leader moved). The
        wrist is the median of its estimates over the last REAIM_WINDOW: the leader holds the object still, and a
        2-D detector's error that persists a frame or two is not a move. The test is on the wrist, not on the goal:
        Algorithm 1's height, ``height_factor`` |Z_w|, multiplies an error of the wrist's height."""
        wrist, t = leader_wrist(signals), self.data.time
        if np.isfinite(wrist).all():
            self._wrists.append((t, wrist))
        while self._wrists and self._wrists[0][0] < t - REAIM_WINDOW - 1e-9:
            self._wrists.popleft()
        stack = self.controller.active
        if stack is None or self.goal is None or not self._wrists:
            return
        ee = _ee(stack)
        if t < ee.reference.t0 + ee.reference.duration:
            return
        assert self.spec is not None and self.aimed_wrist is not None, "called in a pregrasp state, once entered"
        held = np.median([w for _, w in self._wrists], axis=0)
        if not float(np.linalg.norm(held - self.aimed_wrist)) <= REAIM_DISTANCE:  # also when aimed at no wrist (NaN)
            self.aimed_wrist = held
            self.wrist_height, self.goal = pregrasp_goal(self.spec, held)
            self._move(ee, self.goal, None, REAIM_SHARE * self.spec.move_time)


def _ee(stack: CompiledStack) -> PoseTask:
    """The stack's hand task, ``ee``."""
    task = stack.task(EE_TASK)
    assert isinstance(task, PoseTask), f"stack {stack.name!r}: task {EE_TASK!r} is not a pose task"
    return task


def friction_threshold(task: TaskFile) -> float:
    """The friction coefficient of the task's friction-cone guard (grasp -> manipulate on ``slip_ratio below``)."""
    for transition in task.transitions:
        if task.states[transition.from_].kind == "grasp" and task.states[transition.to].kind == "manipulate":
            for guard in transition.when:
                if guard.signal == "slip_ratio" and guard.below is not None:
                    return guard.below
    return np.inf


def _along(rotation: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Keep the hand's yaw as far as possible and point its approach axis (z) down the object's ``axis``."""
    z = -axis
    x = rotation[:, 0] - (rotation[:, 0] @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])
