"""One task type per module; :data:`TASK_TYPES` maps the YAML ``type`` to its class."""

from isot_cli.control.tasks.base import Task, TaskRows
from isot_cli.control.tasks.cartesian import CartesianTask, OrientationTask, PositionTask
from isot_cli.control.tasks.force import ForceTask
from isot_cli.control.tasks.joint_limit_avoidance import JointLimitAvoidanceTask
from isot_cli.control.tasks.manipulability import ManipulabilityTask
from isot_cli.control.tasks.posture import PostureTask
from isot_cli.control.tasks.regularization import RegularizationTask

TASK_TYPES: dict[str, type[Task]] = {
    "cartesian": CartesianTask,
    "position": PositionTask,
    "orientation": OrientationTask,
    "posture": PostureTask,
    "manipulability": ManipulabilityTask,
    "joint_limit_avoidance": JointLimitAvoidanceTask,
    "force": ForceTask,
    "regularization": RegularizationTask,
}

__all__ = [
    "TASK_TYPES",
    "Task",
    "TaskRows",
    "CartesianTask",
    "PositionTask",
    "OrientationTask",
    "PostureTask",
    "ManipulabilityTask",
    "JointLimitAvoidanceTask",
    "ForceTask",
    "RegularizationTask",
]
