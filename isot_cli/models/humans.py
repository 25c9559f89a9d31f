"""The humans' bodies as the controller sees them: capsules of their segments (simulator ground truth)."""

from __future__ import annotations

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.geometry import Capsules, geom_capsule


class HumanCapsules:
    """Capsules of a person's segments (:data:`~isot_cli.constants.HUMAN_LINK_BODIES`) in the base frame."""

    def __init__(self, model: mujoco.MjModel, prefix: str = C.LEADER):
        bodies, ids, starts, ends, radii = [], [], [], [], []
        for body in C.HUMAN_LINK_BODIES:
            body_id = model.body(prefix + body).id
            for geom in np.flatnonzero(model.geom_bodyid == body_id):
                start, end, radius = geom_capsule(model, int(geom))
                bodies.append(body)
                ids.append(body_id)
                starts.append(start)
                ends.append(end)
                radii.append(radius)
        self.bodies = tuple(bodies)
        self._ids = np.array(ids)
        self._start, self._end, self._radius = np.array(starts), np.array(ends), np.array(radii)

    def __call__(self, data: mujoco.MjData) -> Capsules:
        rotation = data.xmat[self._ids].reshape(-1, 3, 3)
        origin = data.xpos[self._ids]
        return Capsules(
            origin + np.einsum("kij,kj->ki", rotation, self._start),
            origin + np.einsum("kij,kj->ki", rotation, self._end),
            self._radius,
            self.bodies,
        )
