r"""Calibration errors: the camera poses the pipelines believe, against the ones the simulator has.

Each trial draws, per calibrated camera, a rigid error :math:`\Delta = (\delta R, \delta t)` in the camera's optical
frame (translation per axis :math:`\mathcal N(0, \sigma_t / \sqrt 3)`, rotation vector per axis
:math:`\mathcal N(0, \sigma_\theta / \sqrt 3)`, so that :math:`\sigma_t`, :math:`\sigma_\theta` are the RMS length
and angle). The pipelines then map camera points to the base frame with :math:`T \Delta` instead of :math:`T`:

* the eye-in-hand (detection) camera: :math:`T_e^b (T_c^e \Delta)`, a hand-eye error (Eq. 11);
* the fixed tracking camera: :math:`T_c^b \Delta`, an extrinsic error (Eq. 41).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from isot_cli.config.sensing import PoseError
from isot_cli.perception.camera import CameraPose


class PoseOffset(NamedTuple):
    """A drawn calibration error, in the camera's optical frame."""

    translation: np.ndarray  #: (3,) [m]
    rotation_vector: np.ndarray  #: (3,) axis times angle [rad]

    @property
    def rotation(self) -> np.ndarray:
        """The rotation matrix of :attr:`rotation_vector`."""
        angle = float(np.linalg.norm(self.rotation_vector))
        quat = np.array([1.0, 0.0, 0.0, 0.0])
        if angle > 0:
            mujoco.mju_axisAngle2Quat(quat, self.rotation_vector / angle, angle)
        matrix = np.empty(9)
        mujoco.mju_quat2Mat(matrix, quat)
        return matrix.reshape(3, 3)

    def apply(self, pose: CameraPose) -> CameraPose:
        """The believed pose :math:`T \\Delta` of the true one :math:`T`."""
        return CameraPose(pose.rotation @ self.rotation, pose.rotation @ self.translation + pose.translation)

    def as_array(self) -> np.ndarray:
        """(6,): translation [m], rotation vector [rad] (the trial log's form)."""
        return np.concatenate([self.translation, self.rotation_vector])


NO_OFFSET = PoseOffset(np.zeros(3), np.zeros(3))


def draw_offset(spec: PoseError, scale: float, rng: np.random.Generator) -> PoseOffset:
    """One calibration error of RMS length ``spec.translation`` and RMS angle ``spec.rotation`` (times ``scale``)."""
    translation = rng.normal(0.0, spec.translation * scale / math.sqrt(3.0), 3)
    rotation = rng.normal(0.0, math.radians(spec.rotation) * scale / math.sqrt(3.0), 3)
    return PoseOffset(translation, rotation)
