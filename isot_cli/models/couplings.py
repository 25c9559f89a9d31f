"""Couplings between objects that change during a trial: the marker's press-fit cap that pulls off."""

from __future__ import annotations

import mujoco
import numpy as np

from isot_cli import constants as C

_EQUALITY = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)


class PressFit:
    """A weld equality that lets go once the axial force it carries exceeds a retention force.

    The weld's constraint force is read from ``efc_force`` after each step; its component along the fit axis (the
    z axis of ``body1``) is compared with the scene's custom numeric (``cap_retention_force`` [N]). Once released
    it stays released.
    """

    def __init__(
        self, model: mujoco.MjModel, weld: str = C.CAP_FIT_WELD, retention_numeric: str = C.CAP_RETENTION_NUMERIC
    ):
        self.eq = model.equality(weld).id
        self.body = int(model.eq_obj1id[self.eq])
        self.retention = float(model.numeric(retention_numeric).data[0])
        self.released_at: float | None = None
        self.peak_force = 0.0
        self._first: int | None = None  # the weld's first efc row when last found

    @classmethod
    def in_model(cls, model: mujoco.MjModel) -> PressFit | None:
        """The press fit of a scene that has one."""
        try:
            model.equality(C.CAP_FIT_WELD)
        except KeyError:
            return None
        return cls(model)

    def axial_force(self, data: mujoco.MjData) -> float:
        """Force along the fit axis carried by the weld [N] (0 when released): its first three constraint rows (the
        translational ones) projected on the axis."""
        first = self._first_row(data)
        if first is None:
            return 0.0
        axis = data.xmat[self.body].reshape(3, 3)[:, 2]
        return abs(float(data.efc_force[first : first + 3] @ axis))

    def _first_row(self, data: mujoco.MjData) -> int | None:
        """The weld's first ``efc`` row, or None without its three translational rows. The row found last is
        checked first (the weld's own and not preceded by one of it), and searched for when the rows moved (another
        equality switched on or off)."""
        first, efc_id, efc_type = self._first, data.efc_id, data.efc_type
        if (
            first is not None
            and first + 3 <= data.nefc
            and efc_id[first] == self.eq
            and efc_type[first] == _EQUALITY
            and not (first > 0 and efc_id[first - 1] == self.eq and efc_type[first - 1] == _EQUALITY)
        ):
            return first
        rows = np.flatnonzero((efc_type[: data.nefc] == _EQUALITY) & (efc_id[: data.nefc] == self.eq))
        self._first = int(rows[0]) if rows.size >= 3 else None
        return self._first

    def update(self, data: mujoco.MjData) -> bool:
        """Call after each step; returns True on the step the fit lets go."""
        if self.released_at is not None:
            return False
        force = self.axial_force(data)
        self.peak_force = max(self.peak_force, force)
        if force > self.retention:
            data.eq_active[self.eq] = 0
            self.released_at = float(data.time)
            return True
        return False
