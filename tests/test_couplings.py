import mujoco
import pytest

from isot_cli.models.couplings import PressFit
from isot_cli.models.scene import load_scene, reset_home


def pull(force: float, steps: int = 1500):
    model = load_scene("marker_cap").model
    data = mujoco.MjData(model)
    reset_home(model, data)
    fit = PressFit.in_model(model)
    cap, marker = model.body("cap").id, model.body("marker").id
    for i in range(steps):
        ramp = min(1.0, i / 500)
        data.xfrc_applied[cap, 2] = ramp * force
        data.xfrc_applied[marker, 2] = -ramp * force
        mujoco.mj_step(model, data)
        fit.update(data)
    return fit, data.xpos[cap, 2] - data.xpos[marker, 2]


def test_cap_stays_on_below_the_retention_force():
    fit, gap = pull(5.0)
    assert fit.retention == pytest.approx(8.0)
    assert fit.released_at is None
    assert gap == pytest.approx(0.145, abs=1e-3)
    assert fit.peak_force == pytest.approx(5.0, rel=0.05)


def test_cap_comes_off_past_the_retention_force():
    fit, gap = pull(12.0)
    assert fit.released_at is not None
    assert fit.peak_force == pytest.approx(8.0, rel=0.05)
    assert gap > 0.2


def test_scene_without_press_fit():
    assert PressFit.in_model(load_scene("bolt_nut").model) is None
