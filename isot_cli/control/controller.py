"""The stack controller: solves the active stack each tick and switches stacks without a jump."""

from __future__ import annotations

from isot_cli.control.compiler import CompiledStack, StackSolution
from isot_cli.control.constraints import CommandHistory
from isot_cli.control.kinematics import Configuration, RobotKinematics
from isot_cli.control.tasks.cartesian import minimum_jerk


class StackController:
    r"""Holds the active :class:`CompiledStack`. On a switch the new stack's references start from the current
    state; with the new stack's ``blend_time`` T > 0 the command cross-fades over T:
    :math:`\dot q = (1 - s)\,\dot q_{old} + s\,\dot q_{new}`, :math:`s` the minimum-jerk ramp from 0 to 1."""

    def __init__(self, robot: RobotKinematics, dt: float):
        self.robot = robot
        self.dt = dt
        self.active: CompiledStack | None = None
        self.previous: CompiledStack | None = None
        self.switch_time = 0.0
        self.last: StackSolution | None = None
        self.history = CommandHistory.at_rest(robot.n)  #: the command actually sent (blended), for the limits

    def activate(self, stack: CompiledStack, config: Configuration, t: float) -> None:
        """Make ``stack`` the active one at configuration ``config`` and time ``t`` [s]."""
        blending = self.active is not None and stack.spec.blend_time > 0.0 and stack is not self.active
        self.previous = self.active if blending else None
        self.switch_time = t
        stack.reset(config, t)
        self.active = stack

    def command(self, config: Configuration, t: float) -> StackSolution:
        """Joint velocity command [rad/s] at configuration ``config`` and time ``t`` [s]."""
        if self.active is None:
            raise RuntimeError("no stack is active")
        solution = self.active.solve(config, t, self.dt, self.history)
        if self.previous is not None:
            s = minimum_jerk((t - self.switch_time) / self.active.spec.blend_time)
            if s >= 1.0:
                self.previous = None
            else:  # both met the limits around the same last command: so does their convex combination
                old = self.previous.solve(config, t, self.dt, self.history)
                solution = StackSolution((1.0 - s) * old.qdot + s * solution.qdot, solution.errors)
        self.history = CommandHistory(solution.qdot, (solution.qdot - self.history.velocity) / self.dt)
        self.last = solution
        return solution
