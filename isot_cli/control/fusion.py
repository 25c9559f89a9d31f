r"""The static rules of the three visuo-tactile fusion topologies (paper Section I; docs/fusion.md).

* ``traded``: vision or touch drives the arm, never both in one problem; the state machine switches from one to the
  other on a tactile threshold (Algorithm 1's "Manipulate & f_c >= threshold").
* ``hybrid``: a force task and a pose task in one problem, on complementary directions of one task frame:
  :math:`\Gamma_v + \Gamma_f = I`.
* ``shared``: a force task and a pose task in one problem on the same directions: :math:`\Gamma_f \le \Gamma_v`,
  blended by their :math:`\alpha` weights (one level) or ordered by their priorities (two levels).
"""

from __future__ import annotations

from typing import Any, NamedTuple

from isot_cli.config.experiment import TaskFile
from isot_cli.config.stack import CartesianSpec, ForceSpec, OrientationSpec, PositionSpec, StackSpec
from isot_cli.errors import Problem

AXES = ("x", "y", "z")
#: The signals a traded switch from vision to touch may be guarded on (the pads' contact and force).
TACTILE_SIGNALS = ("contact_left", "contact_right", "grasp_established", "slip_ratio", "grip_force")
#: The state kind in which touch drives the follower (the manipulation of Algorithm 1).
TOUCH_STATE = "manipulate"

PoseSpec = CartesianSpec | PositionSpec | OrientationSpec
POSE_SPECS = (CartesianSpec, PositionSpec, OrientationSpec)


def _tasks(stack: StackSpec, kind: type | tuple[type, ...]) -> list[tuple[tuple, Any]]:
    """(location, spec) of every task of ``stack`` of type ``kind``."""
    return [
        (("levels", i, "tasks", j), task)
        for i, level in enumerate(stack.levels)
        for j, task in enumerate(level.tasks)
        if isinstance(task, kind)
    ]


def _position_mask(task: PoseSpec) -> list[int]:
    if isinstance(task, CartesianSpec):
        return list(task.position_mask)
    return list(task.mask) if isinstance(task, PositionSpec) else [0, 0, 0]


def _orientation_mask(task: PoseSpec) -> list[int]:
    if isinstance(task, CartesianSpec):
        return list(task.orientation_mask)
    return list(task.mask) if isinstance(task, OrientationSpec) else [0, 0, 0]


class Directions(NamedTuple):
    """Which of the hand's directions a stack's tasks select, base axes (rotations: the pose tasks' own axes)."""

    position: list[bool]  #: x, y, z under a pose task
    rotation: list[bool]  #: rx, ry, rz under a pose task
    force: list[bool]  #: x, y, z under a force task


def directions(stack: StackSpec) -> Directions:
    """The directions of :class:`Directions` over every level of ``stack``."""
    poses = [t for _, t in _tasks(stack, POSE_SPECS)]
    forces = [t for _, t in _tasks(stack, ForceSpec)]
    return Directions(
        [any(_position_mask(t)[k] for t in poses) for k in range(3)],
        [any(_orientation_mask(t)[k] for t in poses) for k in range(3)],
        [any(t.mask[k] for t in forces) for k in range(3)],
    )


def _names(selected: list[bool], prefix: str = "") -> str:
    return ", ".join(prefix + axis for axis, on in zip(AXES, selected) if on)


def _hard(key: tuple, task: Any) -> bool:
    """A task of a weighted stack, at ``key`` (("levels", i, "tasks", j)), is an equality: declared hard, or in the
    first level with no priority declared."""
    return task.priority == "hard" or (task.priority is None and key[1] == 0)


def fusion_problems(stack: StackSpec) -> list[Problem]:
    """Every way ``stack`` breaks its declared ``fusion`` topology's rule (module docstring)."""
    source = stack.source
    forces = _tasks(stack, ForceSpec)
    poses = _tasks(stack, POSE_SPECS)
    if stack.fusion == "traded":
        if forces and poses:
            names = ", ".join(repr(t.name) for _, t in poses + forces)
            return [
                source.problem(
                    ("fusion",),
                    f"traded gives the arm to vision or to touch, one at a time: this stack holds pose and "
                    f"force tasks ({names}); split them into states switched on a tactile threshold, or declare "
                    "fusion hybrid or shared",
                )
            ]
        return []
    topology = stack.fusion
    if not forces or not poses:
        missing = "force task (type: force)" if not forces else "pose task (cartesian, position or orientation)"
        return [source.problem(("fusion",), f"{topology} fuses a force task with a pose task: no {missing}")]
    problems = []
    frames = {t.frame for _, t in poses + forces}
    for key, force in forces:
        if force.force_frame != "base":
            problems.append(
                source.problem(
                    key + ("force_frame",),
                    f"{topology} compares the force and pose selections in one task frame, the base axes of "
                    "the pose tasks' position masks: use force_frame: base",
                )
            )
    if len(frames) > 1:
        problems.append(
            source.problem(
                ("fusion",),
                f"{topology} splits one task frame: the pose and force tasks act on {', '.join(sorted(frames))}",
            )
        )
    position, rotation, force = directions(stack)
    if topology == "hybrid":
        both = [p and f for p, f in zip(position, force)]
        neither = [not (p or f) for p, f in zip(position, force)]
        if any(both):
            problems.append(
                source.problem(
                    ("fusion",),
                    f"hybrid: direction(s) {_names(both)} under both the pose and the force task "
                    "(hybrid splits the task frame; both on one direction is fusion shared)",
                )
            )
        if any(neither):
            problems.append(source.problem(("fusion",), f"hybrid: direction(s) {_names(neither)} under neither task"))
        if not all(rotation):
            problems.append(
                source.problem(
                    ("fusion",),
                    f"hybrid: rotation(s) {_names([not r for r in rotation], 'r')} under neither task: the "
                    "force task has no torque rows, so the pose task controls every rotation (orientation_mask "
                    "[1, 1, 1])",
                )
            )
    else:
        hard = [t.name for (key, t) in poses + forces if _hard(key, t)]
        if (
            stack.resolution == "weighted"
            and any(_hard(k, t) for k, t in forces)
            and any(_hard(k, t) for k, t in poses)
        ):
            problems.append(
                source.problem(
                    ("fusion",),
                    f"shared under weighted resolution: {', '.join(repr(n) for n in hard)} are all hard, equalities "
                    "that conflict on the shared directions; make the force or the pose task soft (priority: soft) "
                    "to blend them by their weights",
                )
            )
        alone = [f and not p for p, f in zip(position, force)]
        if any(alone):
            problems.append(
                source.problem(
                    ("fusion",),
                    f"shared: direction(s) {_names(alone)} under the force task only (shared puts both on the "
                    "same directions; a split is fusion hybrid)",
                )
            )
    return problems


def blended(stack: StackSpec, level: int, task: object) -> bool:
    """A shared stack's force ``task`` in ``level`` beside a pose task: its rows repeat directions the pose task
    already has, blended by the weights, so they add no dimension to the level (the compiler's checks skip them)."""
    return (
        stack.fusion == "shared"
        and isinstance(task, ForceSpec)
        and any(
            isinstance(other, (CartesianSpec, PositionSpec, OrientationSpec)) for other in stack.levels[level].tasks
        )
    )


def traded_switch_problems(task: TaskFile, stacks: dict[str, StackSpec]) -> list[Problem]:
    """Under ``fusion: traded`` the switch from vision to touch is the state machine's: every state of kind
    :data:`TOUCH_STATE` whose stack (by state name in ``stacks``) is traded is entered only on transitions guarded
    by a tactile threshold (:data:`TACTILE_SIGNALS`)."""
    problems = []
    for state, stack in stacks.items():
        if stack.fusion != "traded" or task.states[state].kind != TOUCH_STATE:
            continue
        for index, transition in enumerate(task.transitions):
            if transition.to != state or task.states[transition.from_].kind == TOUCH_STATE:
                continue
            if not any(guard.signal in TACTILE_SIGNALS for guard in transition.when):
                problems.append(
                    task.source.problem(
                        ("transitions", index, "when"),
                        f"traded fusion (stack {stack.name!r} of state {state!r}): the switch from vision to touch "
                        f"needs a tactile threshold, a guard on one of {', '.join(TACTILE_SIGNALS)} "
                        "(Algorithm 1: Manipulate & f_c >= threshold)",
                    )
                )
    return problems
