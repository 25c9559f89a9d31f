import numpy as np
from conftest import write

from isot_cli import constants as C
from isot_cli.config.stack import StackSpec
from isot_cli.config.validation import load
from isot_cli.control.compiler import compile_stack
from isot_cli.control.loop import start_at_home
from isot_cli.models.scene import load_scene

SIDEWAYS = """\
name: sideways
resolution: lexicographic
levels:
  - tasks: [{name: ee, type: position, gain: 3.0, max_speed: 0.3}]
  - tasks: [{name: rest, type: regularization}]
constraints:
  - {type: velocity_limits, scale: 0.8}
blend_time: BLEND
"""


def run_switch(tmp_path, robot, blend: float):
    """Move sideways with the pregrasp stack, switch mid-motion to a stack that holds the current position."""
    pregrasp = compile_stack(load(StackSpec, C.STACKS_DIR / "pregrasp.yaml"), robot)
    hold = compile_stack(load(StackSpec, write(tmp_path, "hold.yaml", SIDEWAYS.replace("BLEND", str(blend)))), robot)
    loop = start_at_home(load_scene("workcell").model, pregrasp, robot)
    controller, data = loop.controller, loop.data
    cfg = loop.configuration()
    pregrasp.task("ee").set_target(cfg, 0.0, position=cfg.pose("tcp").position + [0.0, 0.3, -0.1])
    commands = []
    for i in range(1200):
        if i == 600:
            controller.activate(hold, loop.configuration(), data.time)
        loop.tick()
        commands.append(loop.qdot_command.copy())
    commands = np.array(commands)
    return np.abs(np.diff(commands, axis=0)).max(axis=1), commands


def test_switch_without_jump(tmp_path, robot):
    jumps, commands = run_switch(tmp_path, robot, blend=0.2)
    moving = np.linalg.norm(commands[599])
    assert moving > 0.2  # the arm was moving fast when the switch happened
    # the commanded joint velocity changes by less than 2 % of its magnitude per tick across the switch
    assert jumps[590:700].max() < 0.02 * moving
    abrupt, _ = run_switch(tmp_path, robot, blend=0.0)
    assert abrupt[599] > 10 * jumps[599]  # without a blend the same switch jumps


def test_new_stack_starts_from_the_current_state(tmp_path, robot):
    _, commands = run_switch(tmp_path, robot, blend=0.0)
    # the holding stack's reference is the pose at the switch: its command decays, it does not pull back
    assert np.linalg.norm(commands[-1]) < 0.05 * np.linalg.norm(commands[599])
