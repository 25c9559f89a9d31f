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


def test_the_welds_rows_are_found_again_when_another_equality_switches():
    """The cached first row follows the weld when the equality before it (the fingers' coupling) switches off and
    on and its rows move: the force is the one read from the weld's rows searched afresh."""
    import numpy as np

    model = load_scene("marker_cap").model
    data = mujoco.MjData(model)
    reset_home(model, data)
    fit = PressFit.in_model(model)
    before = model.equality("finger_coupling").id
    assert before < fit.eq
    cap, marker = model.body("cap").id, model.body("marker").id
    data.xfrc_applied[cap, 2], data.xfrc_applied[marker, 2] = 3.0, -3.0
    firsts = set()
    for i in range(400):
        data.eq_active[before] = (i // 100) % 2 == 0  # off and on every 0.1 s
        mujoco.mj_step(model, data)
        rows = np.flatnonzero(
            (data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (data.efc_id[: data.nefc] == fit.eq)
        )
        axis = data.xmat[fit.body].reshape(3, 3)[:, 2]
        assert fit.axial_force(data) == abs(float(data.efc_force[rows[:3]] @ axis))
        firsts.add(int(rows[0]))
    assert len(firsts) == 2  # the weld's rows did move
    assert fit.axial_force(data) > 2.0  # the fit carries the pull
