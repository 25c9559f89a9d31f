r"""The gripper's force-based primary task (paper III-A): grip force modulated from the measured contact force.

.. math::

    f_d = \min\big(\max(b^j f_{min},\ s\,\max_p\lVert f_{t,p}\rVert / \mu),\ f_{max}\big), \qquad
    \dot u = -k\,(f_d - \min_p f_{n,p})

:math:`f_{n,p}` and :math:`f_{t,p}` are the normal and tangential parts of :math:`\chi_f = R_s^b f_c^s` of pad p:
the largest shear sets the force and the weaker pad is driven to it, so that both pads stay inside the cone.
:math:`u` is the gripper's opening command [m], :math:`b` = ``recovery_boost`` and :math:`j` the number of contact
recoveries so far (each regrasp holds harder). Integral action: the commanded opening keeps closing until the
normal force meets :math:`f_d`, and opens when it exceeds it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from isot_cli.config.stack import GripForceSpec


class PadForce(Protocol):
    """One pad's contact force, as the grip-force task reads it (read-only: a NamedTuple satisfies it)."""

    @property
    def normal(self) -> float:
        """[N]"""

    @property
    def tangential(self) -> np.ndarray:
        """(3,) base frame [N]"""


class GripCommand(NamedTuple):
    opening: float  #: new opening command per finger [m]
    desired: float  #: f_d [N]
    normal: float  #: f_n of the weaker pad, the smaller normal force (the one driven to f_d) [N]


class GripForceTask:
    def __init__(self, spec: GripForceSpec):
        self.spec = spec

    def desired_force(self, pads: Sequence[PadForce], recoveries: int = 0) -> float:
        """:math:`f_d` [N], with :math:`f_{min}` raised by ``recovery_boost`` per contact recovery so far."""
        s = self.spec
        shear = max(math.hypot(*p.tangential) for p in pads)
        floor = s.min_force * s.recovery_boost**recoveries
        return min(max(floor, s.safety * shear / s.mu), s.max_force)

    def command(self, opening: float, pads: Sequence[PadForce], dt: float, recoveries: int = 0) -> GripCommand:
        """One control period [s] of the integral law from the current opening command [m]."""
        desired = self.desired_force(pads, recoveries)
        normal = min(p.normal for p in pads)
        rate = float(np.clip(-self.spec.gain * (desired - normal), -self.spec.max_rate, self.spec.max_rate))
        return GripCommand(max(opening + rate * dt, 0.0), desired, normal)
