"""The HRC follower's state logic (``agents/robot.py``) on the real scene, stacks and solver."""

import copy

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.agents.robot import REAIM_DISTANCE, REAIM_WINDOW, RobotFollower
from isot_cli.models.scene import reset_home
from isot_cli.trial.plan import plan_trial
from isot_cli.trial.runner import load_task


def _follower():
    task = load_task(C.TASKS_DIR / "bolt_nut.yaml")
    plan = plan_trial(task, "hrc").compiled()
    model = copy.deepcopy(plan.scene.load().model)
    data = mujoco.MjData(model)
    reset_home(model, data, plan.scene.robot_description)
    follower = RobotFollower(
        model, data, task.states, task.object, plan.stacks, plan.robot, horizon=10.0, contact_force=0.5
    )
    return follower, task.states["pregrasp"]


def _wrist(z: float) -> dict[str, float]:
    return {"leader_wrist_x": 0.5, "leader_wrist_y": 0.4, "leader_wrist_z": z}


def _hold(follower, signals, seconds):
    """Ticks the control loop for ``seconds``, the state logic at the 100 Hz signal rate."""
    for tick in range(int(round(seconds / follower.model.opt.timestep))):
        if tick % 10 == 0:
            follower.update(signals)
        follower.tick()


def test_a_pregrasp_hand_reaims_on_the_held_wrist_not_on_a_frame():
    """Algorithm 1's goal height is height_factor |Z_w|: a wrist estimate 6 cm high for one tracking frame would
    move the goal 24 cm. The hand re-aims only when the median wrist of the last REAIM_WINDOW has moved more than
    REAIM_DISTANCE: not for the frame, but once the leader holds the wrist there."""
    follower, spec = _follower()
    follower.enter("pregrasp", _wrist(0.12))
    goal = follower.goal.copy()
    assert np.isclose(goal[2], spec.height_factor * 0.12)
    _hold(follower, _wrist(0.12), spec.move_time + 0.1)
    rise = REAIM_DISTANCE + 0.01
    _hold(follower, _wrist(0.12 + rise), 0.2)  # one tracking frame
    _hold(follower, _wrist(0.12), REAIM_WINDOW)
    assert np.array_equal(follower.goal, goal)
    _hold(follower, _wrist(0.12 + rise), REAIM_WINDOW)
    assert np.isclose(follower.goal[2], spec.height_factor * (0.12 + rise))
