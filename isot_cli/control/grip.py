r"""The gripper's force-based primary task (paper III-A): grip force modulated from the measured contact force.

.. math::

    f_d = \mathrm{clip}\big(\max(f_{min},\ s\,\lVert f_t\rVert / \mu),\ 0,\ f_{max}\big), \qquad
    \dot u = -k\,(f_d - f_n)

:math:`f_n` and :math:`f_t` are the normal and tangential parts of :math:`\chi_f = R_s^b f_c^s` of the worst pad
(the one nearest the cone's edge), :math:`u` the gripper's opening command [m]. Integral action: the commanded
opening keeps closing until the normal force meets :math:`f_d`, and opens when it exceeds it.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, Sequence

import numpy as np

from isot_cli.config.stack import GripForceSpec


class PadForce(Protocol):
    normal: float  #: [N]
    tangential: np.ndarray  #: (3,) base frame [N]


class GripCommand(NamedTuple):
    opening: float  #: new opening command per finger [m]
    desired: float  #: f_d [N]
    normal: float  #: f_n of the worst pad [N]


class GripForceTask:
    def __init__(self, spec: GripForceSpec):
        self.spec = spec

    def desired_force(self, pads: Sequence[PadForce]) -> float:
        s = self.spec
        shear = max(float(np.linalg.norm(p.tangential)) for p in pads)
        return float(np.clip(max(s.min_force, s.safety * shear / s.mu), 0.0, s.max_force))

    def command(self, opening: float, pads: Sequence[PadForce], dt: float) -> GripCommand:
        """One control period [s] of the integral law from the current opening command [m]."""
        desired = self.desired_force(pads)
        normal = min(p.normal for p in pads)
        rate = float(np.clip(-self.spec.gain * (desired - normal), -self.spec.max_rate, self.spec.max_rate))
        return GripCommand(max(opening + rate * dt, 0.0), desired, normal)
