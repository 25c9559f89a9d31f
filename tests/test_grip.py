import numpy as np
import pytest

from isot_cli.config.stack import GripForceSpec
from isot_cli.control.grip import GripForceTask
from isot_cli.perception.contacts import PadContact

SPEC = GripForceSpec(min_force=15.0, safety=2.0, mu=0.75, max_force=40.0, gain=0.002, max_rate=0.05)


def pads(normal: float, shear: float) -> list[PadContact]:
    return [PadContact(normal, np.array([shear, 0.0, 0.0]), None)] * 2


@pytest.mark.parametrize("shear, desired", [(0.0, 15.0), (3.0, 15.0), (7.5, 20.0), (30.0, 40.0)])
def test_desired_force_keeps_the_contact_inside_the_cone(shear, desired):
    assert GripForceTask(SPEC).desired_force(pads(10.0, shear)) == pytest.approx(desired)


def test_integral_law_closes_below_and_opens_above_the_desired_force():
    task, dt = GripForceTask(SPEC), 0.001
    closing = task.command(0.02, pads(10.0, 0.0), dt)  # 5 N short of f_min
    assert closing.opening == pytest.approx(0.02 - 0.002 * 5.0 * dt)
    opening = task.command(0.02, pads(30.0, 0.0), dt)
    assert opening.opening == pytest.approx(0.02 + 0.002 * 15.0 * dt)
    capped = task.command(0.02, pads(1000.0, 0.0), dt)
    assert capped.opening == pytest.approx(0.02 + SPEC.max_rate * dt)
    assert task.command(0.0, pads(0.0, 0.0), dt).opening == 0.0
