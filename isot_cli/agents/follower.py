"""What a trial drives as its follower (:class:`Follower`), and the grasp logic both followers share.

:class:`~isot_cli.agents.robot.RobotFollower` (HRC: the Panda under the compiled stacks) and
:class:`~isot_cli.agents.human_follower.HumanFollower` (HHC: a second person's arm) go through the same switching
states; :func:`~isot_cli.trial.collab.run_trial` sees either only through :class:`Follower`. What both do alike is
here once: where the pregrasp goes, the object as the guard signals give it, the lift height, the opening of the
approach, and when a closing grasp has failed. How each moves, grips and recovers stays with it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple, Protocol, runtime_checkable

import numpy as np

from isot_cli.config.experiment import StateKind, StateSpec, TaskFile
from isot_cli.config.references import task_references
from isot_cli.config.stack import StackSpec
from isot_cli.control.fusion import traded_switch_problems
from isot_cli.errors import Problem

if TYPE_CHECKING:
    from isot_cli.control.kinematics import JointLimits
    from isot_cli.control.monitor import LimitsMonitor

#: Time allowed for the fingers (or the pinch) to close on the object before the grasp counts as failed [s].
CLOSE_TIME = 1.0
#: A grasp that is re-seated (robot) or recovered in place (person) opens this long before closing again [s].
REOPEN_TIME = 0.3
#: Lowest lift: the object is raised at least this much above its grasp height [m].
MIN_LIFT = 0.03
#: The highest lift above the grasp: what the leader's yielding arm follows at the hold-up pose [m].
MAX_LIFT = 0.08
#: Finger (pinch) clearance beyond the object's half width while approaching it [m].
APPROACH_CLEARANCE = 0.012
#: Fingers closed this far inside the object's half width hold nothing: the grasp failed [m].
EMPTY_CLOSURE = 0.006


@runtime_checkable
class Follower(Protocol):
    """The follower as the trial loop drives it: :meth:`enter` on the initial state and on every transition,
    :meth:`update` at the signal rate (100 Hz), :meth:`tick` at every physics step (1 kHz), and the follower-side
    guard signals :meth:`at_target` and :meth:`grasp_failed`. The rest is what the trial logs and reports."""

    # read-only members (properties): the trial only reads them, and each follower may narrow their types (the
    # robot always has a limits monitor, a person never)
    @property
    def tool_site(self) -> int:
        """The site logged as the tool: the robot's TCP, the person's pinch point."""

    @property
    def tactile_sensors(self) -> tuple[str, ...]:
        """The two pads' MuJoCo tactile sensors (logged taxels)."""

    @property
    def monitor(self) -> LimitsMonitor | None:
        """The robot's limits monitor (its report and violation); None for a person."""

    @property
    def aborted(self) -> str | None:
        """Why the follower gave up, once it has (the trial's failure); None until then."""

    @property
    def grip_log(self) -> tuple[float, float]:
        """f_d, f_n of the grip-force task [N]; NaN without one."""

    @property
    def limits(self) -> JointLimits | None:
        """The robot's joint limits (the Eq. 7 / Eq. 8 indices); None for a human arm, where they are undefined."""

    @property
    def q(self) -> np.ndarray:
        """The arm's joint positions [rad]."""

    @property
    def qdot(self) -> np.ndarray:
        """The arm's joint velocities [rad/s]."""

    @property
    def qdot_command(self) -> np.ndarray:
        """The joint velocities commanded at the last tick [rad/s]."""

    @property
    def wrist(self) -> np.ndarray:
        """The follower's wrist, world frame [m]."""

    def at_target(self) -> bool:
        """The ``at_target`` signal: the state's motion has ended at its goal (never in a grasp)."""

    def grasp_failed(self) -> bool:
        """The ``grasp_failed`` signal: the fingers have been closing for CLOSE_TIME and hold nothing."""

    def enter(self, name: str, signals: Mapping[str, float]) -> None:
        """Enter state ``name`` of the task with the guard signals of the instant."""

    def update(self, signals: Mapping[str, float]) -> None:
        """The state's logic at the signal rate (the grasp's sub-phases; a person's grip force)."""

    def tick(self) -> None:
        """One physics step of the follower: its commands, then ``mj_step``."""


class Sighting(NamedTuple):
    """The object as the guard signals give it."""

    position: np.ndarray  #: its grasp point [m]
    axis: np.ndarray  #: its axis, unit, turned to point up (z >= 0) [-]


def seen_position(signals: Mapping[str, float]) -> np.ndarray | None:
    """The object's grasp point (``object_x``, ``object_y``, ``object_z``) [m]; None while it is not seen."""
    seen = np.array([signals[f"object_{c}"] for c in "xyz"])
    return seen if np.all(np.isfinite(seen)) else None


def seen_object(signals: Mapping[str, float]) -> Sighting | None:
    """The object's grasp point and axis (``object_axis_*``, turned up); None unless both are seen."""
    seen = np.array([signals[f"object_{c}"] for c in "xyz"])
    axis = np.array([signals[f"object_axis_{c}"] for c in "xyz"])
    if not (np.all(np.isfinite(seen)) and np.all(np.isfinite(axis))):
        return None
    return Sighting(seen, axis / np.linalg.norm(axis) * (1.0 if axis[2] >= 0.0 else -1.0))


class PregraspGoal(NamedTuple):
    wrist_height: float  #: |Z_w|, the height of the leader's wrist as the pregrasp starts [m]
    position: np.ndarray  #: above the leader's wrist at ``height_factor`` x |Z_w| [m]


def leader_wrist(signals: Mapping[str, float]) -> np.ndarray:
    """The leader's wrist in ``signals``, robot base frame (NaN while unseen) [m]."""
    return np.array([signals["leader_wrist_x"], signals["leader_wrist_y"], signals["leader_wrist_z"]])


def pregrasp_goal(spec: StateSpec, wrist: np.ndarray) -> PregraspGoal:
    """Where the hand goes in a pregrasp state ``spec`` (Algorithm 1): over the leader's ``wrist`` [m]."""
    wrist_height = abs(float(wrist[2]))
    return PregraspGoal(wrist_height, np.array([wrist[0], wrist[1], spec.height_factor * wrist_height]))


def lift_height(spec: StateSpec, wrist_height: float | None, z: float) -> float:
    """How high a manipulate state ``spec`` lifts the hand: ``lift_factor`` x |Z_w| (``wrist_height``), at least
    MIN_LIFT and at most MAX_LIFT above its height ``z`` at the grasp [m] (an estimate of |Z_w| that is too high
    must not lift the object out of the leader's hand)."""
    return min(max(spec.lift_factor * (wrist_height or 0.0), z + MIN_LIFT), z + MAX_LIFT)


def approach_opening(width: float) -> float:
    """The opening per finger (pinch) while approaching an object ``width`` wide [m]."""
    return 0.5 * width + APPROACH_CLEARANCE


def closing_too_long(spec: StateSpec | None, phase: str, phase_time: float, t: float) -> bool:
    """In a grasp state, the fingers have been closing since ``phase_time`` for more than CLOSE_TIME at ``t``
    [s]."""
    return spec is not None and spec.kind == "grasp" and phase == "closing" and t - phase_time > CLOSE_TIME


def closed_on_nothing(opening: float, width: float) -> bool:
    """Fingers at ``opening`` [m] have closed EMPTY_CLOSURE inside the half width of an object ``width`` wide
    [m]: nothing is between them."""
    return opening < 0.5 * width - EMPTY_CLOSURE


#: The task of every stack outside a home state that the follower moves the hand with (its goal in pregrasp,
#: grasp and manipulate, ``at_target`` in all of them): a task of one of EE_TYPES (a position target) [-].
EE_TASK = "ee"
EE_TYPES = ("cartesian", "position")


def stack_contract(kind: StateKind, stack: StackSpec) -> str | None:
    """Why the follower cannot run ``stack`` in a state of ``kind``, or ``None`` when it can: a home state's stack
    must start with a posture task (``at_target`` is its target reached), every other one must have the
    :data:`EE_TASK` of a type in :data:`EE_TYPES`. :func:`contract_problems` reports it against the state."""
    tasks = [task for level in stack.levels for task in level.tasks]
    if kind == "home":
        if tasks[0].type == "posture":
            return None
        return (
            f"stack {stack.name!r} starts with {tasks[0].type} task {tasks[0].name!r}: in a home state the "
            "follower is home when the stack's first task, which must be a posture task, reaches its target"
        )
    types = " or ".join(EE_TYPES)
    ee = next((task for task in tasks if task.name == EE_TASK), None)
    if ee is None:
        return (
            f"stack {stack.name!r} has no task named {EE_TASK!r}: in a {kind} state the follower moves the hand "
            f"with it, which must be a {types} task"
        )
    if ee.type not in EE_TYPES:
        return (
            f"task {EE_TASK!r} of stack {stack.name!r} has type {ee.type}: in a {kind} state the follower gives "
            f"it position targets, so it must be a {types} task"
        )
    return None


def contract_problems(task: TaskFile, stacks: Mapping[Path, StackSpec]) -> list[Problem]:
    """One problem per state whose stack (validated, by its file in ``stacks``) the follower cannot run in a
    state of that kind (:func:`stack_contract`), at the task file's ``states.<name>.stack``; and per transition
    that switches a traded stack from vision to touch on no tactile threshold
    (:func:`~isot_cli.control.fusion.traded_switch_problems`)."""
    problems, by_state = [], {}
    for reference in task_references(task):
        if reference.key[-1] != "stack" or reference.path not in stacks:
            continue
        state = str(reference.key[1])  # ("states", name, "stack")
        by_state[state] = stacks[reference.path]
        if message := stack_contract(task.states[state].kind, stacks[reference.path]):
            problems.append(task.source.problem(reference.key, f"{message} (stack file {reference.path})"))
    return problems + traded_switch_problems(task, by_state)
