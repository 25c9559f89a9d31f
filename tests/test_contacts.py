import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.models.scene import load_scene, reset_home
from isot_cli.perception.contacts import GraspContacts


def test_contact_forces_are_mujocos_own_for_every_contact():
    """The forces read from the constraint rows at once are mj_contactForce's, contact by contact (bitwise)."""
    model = load_scene("bolt_nut").model
    data = mujoco.MjData(model)
    reset_home(model, data)
    for _ in range(300):
        mujoco.mj_step(model, data)
    assert data.ncon > 0 and model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    contacts = GraspContacts(model, C.FINGER_BODIES, "nut")
    every = np.arange(data.ncon)
    expected = np.empty((data.ncon, 6))
    for row, i in zip(expected, every):
        mujoco.mj_contactForce(model, data, int(i), row)
    assert np.array_equal(contacts._forces(data, data.contact, every), expected[:, :3])
    assert np.abs(expected[:, 0]).max() > 0.0  # some contact carries a force


def test_a_contact_counts_for_a_pad_only_between_that_pad_and_the_body():
    model = load_scene("bolt_nut").model
    contacts = GraspContacts(model, C.FINGER_BODIES, "nut")
    nut = model.body("nut").id
    for a in range(model.ngeom):
        for b in range(model.ngeom):
            pads = [k for k, pad in enumerate(contacts.pads) if a in pad and model.geom_bodyid[b] == nut]
            pads += [k for k, pad in enumerate(contacts.pads) if b in pad and model.geom_bodyid[a] == nut]
            assert contacts._pair_pad[a, b] == (pads[0] if pads else -1)
