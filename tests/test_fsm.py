"""The switching state machine with injected signals: every bundled transition, recovery edges included."""

import math

import pytest
from conftest import write

from isot_cli import constants as C
from isot_cli.config.experiment import TaskFile
from isot_cli.config.validation import load
from isot_cli.errors import InputError
from isot_cli.fsm import StateMachine


@pytest.fixture(scope="module")
def task():
    return load(TaskFile, C.TASKS_DIR / "bolt_nut.yaml")


def base_signals(**values):
    signals = {
        "leader_holding_up": 0,
        "leader_open_palm": 0,
        "leader_at_home": 0,
        "object_visible": 0,
        "at_target": 0,
        "grasp_established": 0,
        "grasp_failed": 0,
        "slip_ratio": math.nan,
        "task_progress": 0,
    }
    signals.update(values)
    return signals


def drive(machine, signals, start, duration, step=0.01):
    """Feed constant signals for ``duration`` [s]; return the first transition, if any."""
    t = start
    while t <= start + duration + 1e-9:
        event = machine.update(t, signals)
        if event is not None:
            return event
        t = round(t + step, 6)
    return None


@pytest.mark.parametrize(
    "state,signals,target,dwell",
    [
        ("home", dict(leader_holding_up=1), "pregrasp", 0.2),
        ("pregrasp", dict(at_target=1, object_visible=0), "home", 2.0),
        ("pregrasp", dict(at_target=1, object_visible=1), "grasp", 0.2),
        ("grasp", dict(grasp_failed=1), "pregrasp", 0.0),
        ("grasp", dict(grasp_established=1, slip_ratio=0.3), "manipulate", 0.1),
        ("manipulate", dict(slip_ratio=0.9), "grasp", 0.05),
        ("manipulate", dict(leader_open_palm=1, slip_ratio=0.2), "release", 0.2),
        ("release", dict(leader_at_home=1), "home", 0.3),
    ],
)
def test_every_transition_fires_after_its_dwell_time(task, state, signals, target, dwell):
    machine = StateMachine(task.transitions, task.initial)
    machine.state = state
    event = drive(machine, base_signals(**signals), 0.0, dwell + 0.5)
    assert event is not None and event.source == state and event.target == target
    assert event.time == pytest.approx(dwell, abs=0.011)
    assert machine.state == target


def test_dwell_restarts_when_a_guard_drops(task):
    machine = StateMachine(task.transitions, task.initial)
    assert drive(machine, base_signals(leader_holding_up=1), 0.0, 0.15) is None
    assert drive(machine, base_signals(), 0.16, 0.0) is None  # drops once
    event = drive(machine, base_signals(leader_holding_up=1), 0.17, 0.5)
    assert event.time == pytest.approx(0.37, abs=0.011)


def test_nan_never_satisfies_a_guard(task):
    machine = StateMachine(task.transitions, task.initial)
    machine.state = "grasp"
    assert drive(machine, base_signals(grasp_established=1, slip_ratio=math.nan), 0.0, 1.0) is None


def test_recovery_is_not_taken_once_the_task_is_done(task):
    machine = StateMachine(task.transitions, task.initial)
    machine.state = "manipulate"
    assert drive(machine, base_signals(slip_ratio=0.9, task_progress=1.0), 0.0, 1.0) is None


BAD = """\
name: t
scene: bolt_nut
object: {body: bolt, grasp_body: nut, grasp_site: nut_center, base_site: bolt_base, width: 0.02}
leader: {action: {type: screw}}
states:
  home: {kind: home, stack: home}
  grasp: {kind: grasp, stack: grasp}
  lost: {kind: release, stack: release}
transitions:
  - {from: home, to: grasp, when: [{signal: leader_holding_upp, above: 0.5}]}
  - {from: grasp, to: hoem, when: [{signal: at_target, above: 0.5}]}
"""


def test_static_checks_unknown_signal_and_state(tmp_path):
    with pytest.raises(InputError) as info:
        load(TaskFile, write(tmp_path, "t.yaml", BAD))
    lines = [str(p) for p in info.value.problems]
    assert any(
        ":10: transitions[0].when[0]: unknown signal 'leader_holding_upp'; did you mean 'leader_holding_up'?" in line
        for line in lines
    ), lines


def test_static_checks_unreachable_and_stuck_states(tmp_path):
    text = BAD.replace("leader_holding_upp", "leader_holding_up").replace("hoem", "home")
    with pytest.raises(InputError) as info:
        load(TaskFile, write(tmp_path, "t.yaml", text))
    (line,) = [str(p) for p in info.value.problems]
    assert "unreachable from 'home': lost" in line and "no transition out of: lost" in line
