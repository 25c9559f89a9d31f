"""The humans' bodies as the controller sees them: capsules of their segments (simulator ground truth)."""

from __future__ import annotations

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.geometry import Capsule, geom_capsule


class HumanCapsules:
    """Capsules of a person's segments (:data:`~isot_cli.constants.HUMAN_LINK_BODIES`) in the base frame."""

    def __init__(self, model: mujoco.MjModel, prefix: str = C.LEADER):
        self.parts = []
        for body in C.HUMAN_LINK_BODIES:
            body_id = model.body(prefix + body).id
            for geom in np.flatnonzero(model.geom_bodyid == body_id):
                self.parts.append((body, body_id, *geom_capsule(model, int(geom))))

    def __call__(self, data: mujoco.MjData) -> list[Capsule]:
        out = []
        for body, body_id, start, end, radius in self.parts:
            rotation = data.xmat[body_id].reshape(3, 3)
            origin = data.xpos[body_id]
            out.append(Capsule(origin + rotation @ start, origin + rotation @ end, radius, body))
        return out
