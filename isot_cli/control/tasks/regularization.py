"""Joint-velocity regularization."""

from __future__ import annotations

import numpy as np

from isot_cli.control.kinematics import RobotKinematics
from isot_cli.control.tasks.base import Task, TaskRows


class RegularizationTask(Task):
    r""":math:`\dot q = 0`: the minimum-velocity tie-break, usually at low weight in the last level."""

    @property
    def dim(self) -> int:
        return self.n

    def rows(self, robot: RobotKinematics, t: float) -> TaskRows:
        zero = np.zeros(self.n)
        return TaskRows(np.eye(self.n), zero, zero)
