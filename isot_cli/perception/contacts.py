"""Contact forces between the follower's finger pads and the grasped object (MuJoCo's ``mj_contactForce``)."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from isot_cli.kernels import kernels


class PadContact(NamedTuple):
    normal: float  #: normal force [N]
    tangential: np.ndarray  #: tangential force, base frame (3,) [N]
    centroid: np.ndarray | None  #: force-weighted contact point, base frame [m]


class GraspContacts:
    """Per pad: the contacts between its geoms and the geoms of ``body``."""

    def __init__(self, model: mujoco.MjModel, pad_bodies: tuple[str, str], body: str):
        self.model = model
        self.pads = [set(np.flatnonzero(model.geom_bodyid == model.body(b).id)) for b in pad_bodies]
        self._pad_geoms = set().union(*self.pads)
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
        ).astype(np.int32)
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC

    def contact_forces(self, data: mujoco.MjData) -> np.ndarray:
        """(normal, tangent 1, tangent 2) force [N] of every contact in its contact frame, by ``mj_contactForce``
        (ncon x 3)."""
        forces = np.empty((data.ncon, 6))
        for i, row in enumerate(forces):
            mujoco.mj_contactForce(self.model, data, i, row)
        return np.ascontiguousarray(forces[:, :3])

    def applied_force(self, data: mujoco.MjData, shear: bool = False) -> np.ndarray:
        """The net force the pads exert on the body, base frame (3,) [N]: each pad contact's ``mj_contactForce``
        (the force on the contact's second geom, by its first) in the base frame, signed for the body; with
        ``shear`` only its tangential part (the contact frame's tangent plane)."""
        total, wrench = np.zeros(3), np.empty(6)
        first_row = 1 if shear else 0
        for i in range(data.ncon):
            contact = data.contact[i]
            first, second = int(contact.geom[0]), int(contact.geom[1])
            if first < 0 or second < 0 or self._pair_pad[first, second] < 0:
                continue
            mujoco.mj_contactForce(self.model, data, i, wrench)
            force = contact.frame.reshape(3, 3)[first_row:].T @ wrench[first_row:3]
            total += force if first in self._pad_geoms else -force
        return total

    def shear_force(self, data: mujoco.MjData) -> np.ndarray:
        """:meth:`applied_force`'s tangential part: the pads' shear on the body, base frame (3,) [N]."""
        return self.applied_force(data, shear=True)

    def measure(self, data: mujoco.MjData) -> list[PadContact]:
        """Per pad: the normal forces of its contacts with the body summed, their tangential forces in the base
        frame summed, and the normal-force-weighted centroid of their positions (None without normal force).
        Compiled (``_kernels.pad_contacts``): with elliptic cones it reads the contact forces from their constraint rows
        as ``mj_contactForce`` does, with pyramidal ones it is given :meth:`contact_forces`."""
        if not data.ncon:
            return [PadContact(0.0, np.zeros(3), None) for _ in self.pads]
        contact = data.contact  # a new view object at each access
        forces = None if self._elliptic else self.contact_forces(data)
        out = np.empty((len(self.pads), kernels.PAD_COLUMNS))
        kernels.pad_contacts(
            contact.geom,
            self._pair_pad,
            contact.efc_address,
            contact.dim,
            data.efc_force,
            contact.frame,
            contact.pos,
            forces,
            out,
        )
        return [PadContact(float(row[0]), row[1:4], row[4:7] / row[0] if row[0] > 1e-9 else None) for row in out]


def slip_ratio(contacts: list[PadContact]) -> float:
    """The friction-cone criterion's ratio |f_t| / f_n, worst pad (inf with no normal force on a pad)."""
    ratios = [float(np.linalg.norm(c.tangential)) / c.normal if c.normal > 1e-6 else np.inf for c in contacts]
    return max(ratios)
