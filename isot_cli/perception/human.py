"""The human follower's perception (HHC): a person sees the leader and the object late and with noise, and feels its
own pinch through the skin, also late. It wraps the ground-truth instrument, which stays the logged truth
(``.truth``, ``last_contacts``). Parameters: :class:`~isot_cli.config.experiment.HumanPerceptionSpec`."""

from __future__ import annotations

from collections import deque

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.config.experiment import HumanPerceptionSpec
from isot_cli.perception.contacts import PadContact
from isot_cli.perception.ground_truth import GroundTruthPerception

#: Signals the person sees (the state ``visual_delay`` ago); the others it feels (``tactile_delay`` ago).
SEEN = (
    "leader_holding_up",
    "leader_open_palm",
    "leader_at_home",
    "leader_wrist_x",
    "leader_wrist_y",
    "leader_wrist_z",
    "object_visible",
    "object_x",
    "object_y",
    "object_z",
    "object_axis_x",
    "object_axis_y",
    "object_axis_z",
    "task_progress",
)
FELT = ("contact_left", "contact_right", "grasp_established", "slip_ratio", "grip_force", "load_force", "grip_margin")
#: A digit touches above this normal force [N] (as the ground-truth instrument).
TOUCH = 0.05


def skin_friction(model: mujoco.MjModel) -> float:
    """The friction the follower's fingertips feel on contact [-]: the pad geoms' sliding friction, which their
    priority makes the contact's (``robots/human/human.xml``). People adapt their grip to the friction they feel on
    contact (Johansson & Westling 1984)."""
    return float(model.geom_friction[model.geom(C.FOLLOWER_PAD_GEOMS[0]).id, 0])


def felt_grip(contacts: list[PadContact], mu: float) -> dict[str, float]:
    """``load_force``: the load the digits carry, |sum of their tangential forces| [N]; ``grip_margin``: the worst
    digit's relative safety margin 1 - |f_t| / (mu f_n) [-], NaN unless both digits touch."""
    load = float(np.linalg.norm(sum(c.tangential for c in contacts)))
    if not all(c.normal > TOUCH for c in contacts):
        return {"load_force": load, "grip_margin": np.nan}
    margin = min(1.0 - float(np.linalg.norm(c.tangential)) / (mu * c.normal) for c in contacts)
    return {"load_force": load, "grip_margin": margin}


class HumanPerception:
    """A person's :class:`~isot_cli.perception.base.Perception`, through ``truth``, the instrument it wraps (no
    pipeline stages: ``seconds``, ``tracked_wrist`` and ``close`` are the instrument's). The errors of the seen
    positions and axis are drawn per fixation, i.e. each time the follower's state changes, and hold during it (a
    static scene looks static)."""

    def __init__(self, truth: GroundTruthPerception, spec: HumanPerceptionSpec, rng: np.random.Generator):
        self.truth, self.rng = truth, rng
        self.spec, self.skin_friction = spec, skin_friction(truth.model)
        self.history: deque[tuple[float, dict[str, float]]] = deque()
        self.fixation: str | None = None
        self.errors = np.zeros((3, 3))  # leader wrist [m], object [m], axis tilt [rad]
        self.last_signals: dict[str, float] = {}

    @property
    def last_contacts(self):
        return self.truth.last_contacts

    @property
    def seconds(self) -> dict[str, float]:
        return self.truth.seconds

    def tracked_wrist(self) -> np.ndarray:
        return self.truth.tracked_wrist()

    def log_arrays(self) -> dict[str, np.ndarray]:
        return {}

    def close(self) -> None:
        self.truth.close()

    def _at(self, t: float) -> dict[str, float]:
        """The latest state sampled at or before ``t`` (the first one before the history is that long)."""
        past = self.history[0][1]
        for time, sample in self.history:
            if time > t + 1e-9:
                break
            past = sample
        return past

    def signals(self, data: mujoco.MjData, state: str | None = None) -> dict[str, float]:
        """Every perception signal and the human ones (``HUMAN_SIGNALS``), the seen ones delayed and noisy."""
        now = self.truth.signals(data, state)
        contacts = self.truth.last_contacts
        assert contacts is not None, "measured by the signals just read"
        now = now | felt_grip(contacts, self.skin_friction)
        self.history.append((data.time, now))
        horizon = data.time - max(self.spec.visual_delay, self.spec.tactile_delay)
        while len(self.history) > 1 and self.history[1][0] <= horizon + 1e-9:
            self.history.popleft()
        if state != self.fixation or not self.last_signals:
            self.fixation = state
            sd = [self.spec.position_noise, self.spec.position_noise, self.spec.axis_noise]
            self.errors = self.rng.normal(0.0, 1.0, (3, 3)) * np.array(sd)[:, None]
        seen, felt = self._at(data.time - self.spec.visual_delay), self._at(data.time - self.spec.tactile_delay)
        out = {k: seen[k] for k in SEEN} | {k: felt[k] for k in FELT}
        for name, error in zip(("leader_wrist", "object"), self.errors):
            keys = [f"{name}_{c}" for c in "xyz"]
            out |= {k: float(out[k] + e) for k, e in zip(keys, error)}
        axis = np.array([out[f"object_axis_{c}"] for c in "xyz"])
        if np.all(np.isfinite(axis)):
            tilt = self.errors[2]
            axis = axis + tilt - (tilt @ axis) * axis
            out |= {f"object_axis_{c}": float(a) for c, a in zip("xyz", axis / np.linalg.norm(axis))}
        self.last_signals = out
        return dict(out)
