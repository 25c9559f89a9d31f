"""Contact forces between the follower's finger pads and the grasped object (MuJoCo's ``mj_contactForce``)."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np


class PadContact(NamedTuple):
    normal: float  #: normal force [N]
    tangential: np.ndarray  #: tangential force, base frame (3,) [N]
    centroid: np.ndarray | None  #: force-weighted contact point, base frame [m]


_AXES = np.arange(3)


class GraspContacts:
    """Per pad: the contacts between its geoms and the geoms of ``body``."""

    def __init__(self, model: mujoco.MjModel, pad_bodies: tuple[str, str], body: str):
        self.model = model
        self.pads = [set(np.flatnonzero(model.geom_bodyid == model.body(b).id)) for b in pad_bodies]
        self.body = model.body(body).id
        pad_of = np.full(model.ngeom, -1)  # geom -> pad index, -1 for other geoms
        for index, pad in enumerate(self.pads):
            pad_of[list(pad)] = index
        on_body = model.geom_bodyid == self.body
        # (geom 1, geom 2) of a contact -> the pad it presses on the body, -1 for any other pair
        self._pair_pad = np.where(
            (pad_of[:, None] >= 0) & on_body[None, :],
            pad_of[:, None],
            np.where((pad_of[None, :] >= 0) & on_body[:, None], pad_of[None, :], -1),
        )
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC

    def _forces(self, data: mujoco.MjData, contact, selected: np.ndarray) -> np.ndarray:
        """(normal, tangent 1, tangent 2) force [N] of each ``selected`` contact in its contact frame, as
        ``mj_contactForce`` gives them: with elliptic cones its copy of the contact's constraint forces, read here
        for all contacts at once (zero for a contact without constraint rows and beyond its ``dim``). ``contact``:
        ``data.contact``, read once by the caller."""
        if not self._elliptic:
            forces = np.empty((len(selected), 6))
            for row, i in zip(forces, selected):
                mujoco.mj_contactForce(self.model, data, int(i), row)
            return forces[:, :3]
        address, dim = contact.efc_address[selected], contact.dim[selected]
        taken = (address[:, None] >= 0) & (_AXES < dim[:, None])
        return np.where(taken, data.efc_force[np.where(taken, address[:, None] + _AXES, 0)], 0.0)

    def measure(self, data: mujoco.MjData) -> list[PadContact]:
        pads = len(self.pads)
        if not data.ncon:
            return [PadContact(0.0, np.zeros(3), None) for _ in range(pads)]
        contact = data.contact  # a new view object at each access
        geom = contact.geom
        pad = self._pair_pad[geom[:, 0], geom[:, 1]]
        selected = np.flatnonzero(pad >= 0)
        if len(selected) == 0:
            return [PadContact(0.0, np.zeros(3), None) for _ in range(pads)]
        forces = self._forces(data, contact, selected)
        frame = contact.frame[selected]  # rows: normal, tangent 1, tangent 2
        tangential = forces[:, 1:2] * frame[:, 3:6] + forces[:, 2:3] * frame[:, 6:9]
        weighted = forces[:, :1] * contact.pos[selected]
        pad = pad[selected]
        out = []
        for k in range(pads):
            mine = pad == k
            normal = float(forces[mine, 0].sum())
            out.append(
                PadContact(
                    normal, tangential[mine].sum(axis=0), weighted[mine].sum(axis=0) / normal if normal > 1e-9 else None
                )
            )
        return out


def slip_ratio(contacts: list[PadContact]) -> float:
    """The friction-cone criterion's ratio |f_t| / f_n, worst pad (inf with no normal force on a pad)."""
    ratios = [float(np.linalg.norm(c.tangential)) / c.normal if c.normal > 1e-6 else np.inf for c in contacts]
    return max(ratios)
