"""Contact forces between the follower's finger pads and the grasped object (MuJoCo's ``mj_contactForce``)."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np


class PadContact(NamedTuple):
    normal: float  #: normal force [N]
    tangential: np.ndarray  #: tangential force, base frame (3,) [N]
    centroid: np.ndarray | None  #: force-weighted contact point, base frame [m]


class GraspContacts:
    """Per pad: the contacts between its geoms and the geoms of ``body``."""

    def __init__(self, model: mujoco.MjModel, pad_bodies: tuple[str, str], body: str):
        self.model = model
        self.pads = [set(np.flatnonzero(model.geom_bodyid == model.body(b).id)) for b in pad_bodies]
        self.body = model.body(body).id
        self._force = np.zeros(6)

    def measure(self, data: mujoco.MjData) -> list[PadContact]:
        out = []
        for pad in self.pads:
            normal, tangential, weighted, total = 0.0, np.zeros(3), np.zeros(3), 0.0
            for i in range(data.ncon):
                contact = data.contact[i]
                g1, g2 = contact.geom1, contact.geom2
                if g1 in pad:
                    other = g2
                elif g2 in pad:
                    other = g1
                else:
                    continue
                if self.model.geom_bodyid[other] != self.body:
                    continue
                mujoco.mj_contactForce(self.model, data, i, self._force)
                frame = contact.frame.reshape(3, 3)  # rows: normal, tangent 1, tangent 2
                normal += self._force[0]
                tangential += self._force[1] * frame[1] + self._force[2] * frame[2]
                weighted += self._force[0] * contact.pos
                total += self._force[0]
            out.append(PadContact(normal, tangential, weighted / total if total > 1e-9 else None))
        return out


def slip_ratio(contacts: list[PadContact]) -> float:
    """The friction-cone criterion's ratio |f_t| / f_n, worst pad (inf with no normal force on a pad)."""
    ratios = [float(np.linalg.norm(c.tangential)) / c.normal if c.normal > 1e-6 else np.inf for c in contacts]
    return max(ratios)
