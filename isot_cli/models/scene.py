"""Build the simulation model of a scene with :class:`mujoco.MjSpec`.

The scene XML files in ``scenes/`` include the robot file; this module attaches the human partners at their mounts
and adds what PlaCo's MJCF parser cannot read (builtin meshes): the 4x4-taxel tactile plates on the finger pads.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.errors import InputError, Problem

#: Tactile surface pose in the finger frame: on the pad's inner face, 0.5 mm proud of the rigid pad (the compressed
#: thickness of a foam sensor). The builtin plate lies in its x-y plane: mesh x -> finger x, mesh y -> finger z,
#: mesh z (the plate normal) -> finger -y, towards the object.
_PAD_FACE_POS = (0.0, -0.0005, 0.045)  # the plate vertices sit at mesh z = -scale_z, i.e. finger y + 1 mm
_PAD_FACE_QUAT = (np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0)
#: Half extent of the taxel grid [m]: the builtin plate has vertices at +-0.75 and +-0.25 of its scale.
_PAD_FACE_SCALE = (0.009, 0.012, 0.001)


class HumanPlacement(NamedTuple):
    """A human attached to the scene: name prefix and the site it stands on."""

    prefix: str
    site: str


class SceneModel(NamedTuple):
    """A compiled scene and the name it was built from."""

    name: str
    model: mujoco.MjModel


def scene_path(name: str):
    if name not in C.SCENES:
        raise InputError([Problem("<scene>", None, "scene", f"unknown scene {name!r}; valid: {', '.join(C.SCENES)}")])
    return C.SCENES_DIR / f"{name}.xml"


def add_tactile_pads(spec: mujoco.MjSpec) -> None:
    """Give each finger pad a 4x4 tactile sensor: 16 taxels, outputs depth [m] then two slip speeds [m/s] each."""
    mesh = spec.add_mesh(name=C.TACTILE_MESH)
    mesh.make_plate(list(C.TACTILE_GRID))
    mesh.scale = _PAD_FACE_SCALE
    for body, surface, sensor in zip(C.FINGER_BODIES, C.TACTILE_SURFACES, C.TACTILE_SENSORS):
        spec.body(body).add_geom(name=surface, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=C.TACTILE_MESH,
                                 pos=_PAD_FACE_POS, quat=_PAD_FACE_QUAT, contype=0, conaffinity=0, group=4,
                                 rgba=[0.9, 0.2, 0.2, 0.6])
        spec.add_sensor(name=sensor, type=mujoco.mjtSensor.mjSENS_TACTILE, objtype=mujoco.mjtObj.mjOBJ_MESH,
                        objname=C.TACTILE_MESH, reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=surface)


def attach_human(spec: mujoco.MjSpec, placement: HumanPlacement) -> None:
    human = mujoco.MjSpec.from_file(str(C.HUMAN_XML))
    spec.attach(human, site=placement.site, prefix=placement.prefix)


def build_spec(name: str, humans: tuple[HumanPlacement, ...] = (HumanPlacement(C.LEADER, C.LEADER_MOUNT_SITE),)
               ) -> mujoco.MjSpec:
    """The uncompiled spec of scene ``name`` with its humans and tactile pads."""
    spec = mujoco.MjSpec.from_file(str(scene_path(name)))
    for placement in humans:
        attach_human(spec, placement)
    add_tactile_pads(spec)
    return spec


@functools.lru_cache(maxsize=8)
def load_scene(name: str, humans: tuple[HumanPlacement, ...] = (HumanPlacement(C.LEADER, C.LEADER_MOUNT_SITE),)
               ) -> SceneModel:
    """Compile scene ``name`` (cached: the model is shared, create one ``MjData`` per simulation)."""
    return SceneModel(name, build_spec(name, humans).compile())


def reset_home(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Put the robot at :data:`~isot_cli.constants.HOME_Q` with the gripper open, and command that pose."""
    mujoco.mj_resetData(model, data)
    for joint, q in zip(C.ARM_JOINTS, C.HOME_Q):
        data.qpos[model.jnt_qposadr[model.joint(joint).id]] = q
    for joint in C.FINGER_JOINTS:
        data.qpos[model.jnt_qposadr[model.joint(joint).id]] = C.GRIPPER_OPEN
    for actuator, q in zip(C.ARM_ACTUATORS, C.HOME_Q):
        data.ctrl[model.actuator(actuator).id] = q
    data.ctrl[model.actuator(C.GRIPPER_ACTUATOR).id] = C.GRIPPER_OPEN
    mujoco.mj_forward(model, data)
