r"""The 24 everyday objects the detector is trained on, built from MuJoCo primitives with real dimensions.

Every class is a rigid set of primitive :class:`Part` s in an object frame whose :math:`+z` is the object's long
(grasp) axis. The two task objects reproduce their scene geometry exactly: ``nut_bolt`` is the bolt with its nut on
top of ``scenes/bolt_nut.xml`` (object frame = the ``bolt`` body) and ``marker_cap`` the capped marker of
``scenes/marker_cap.xml`` (object frame = the ``marker`` body). Sizes are MuJoCo's: radius and half-length for
cylinders and capsules, half-extents for boxes and ellipsoids [m].

:attr:`ObjectClass.radius` and :attr:`ObjectClass.grasp_depth` describe the grasped part for localization (see
:func:`isot_cli.perception.detection.grasp_point`): the radius of the cylinder whose visible surface the camera
samples, and how far below the object's top end the grasp site lies along the axis.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

CYLINDER, BOX, SPHERE, CAPSULE, ELLIPSOID = (
    mujoco.mjtGeom.mjGEOM_CYLINDER,
    mujoco.mjtGeom.mjGEOM_BOX,
    mujoco.mjtGeom.mjGEOM_SPHERE,
    mujoco.mjtGeom.mjGEOM_CAPSULE,
    mujoco.mjtGeom.mjGEOM_ELLIPSOID,
)


class Part(NamedTuple):
    """One primitive geom of an object, in the object frame."""

    type: mujoco.mjtGeom
    size: tuple[float, float, float]  #: MuJoCo geom size [m] (unused entries 0)
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: [m]
    euler: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: intrinsic xyz Euler angles [rad]


class ObjectClass(NamedTuple):
    name: str
    parts: tuple[Part, ...]
    radius: float | None = None  #: radius of the grasped cylindrical part [m], None if not cylindrical
    grasp_depth: float | None = None  #: grasp site below the top end along +z [m], None if no grasp site


def _cyl(r, h, z=0.0, x=0.0, y=0.0, euler=(0.0, 0.0, 0.0)):
    """Cylinder of radius ``r`` and half-length ``h`` centred at (x, y, z)."""
    return Part(CYLINDER, (r, h, 0.0), (x, y, z), euler)


def _box(a, b, c, x=0.0, y=0.0, z=0.0, euler=(0.0, 0.0, 0.0)):
    return Part(BOX, (a, b, c), (x, y, z), euler)


def _cap(r, h, x=0.0, y=0.0, z=0.0, euler=(0.0, 0.0, 0.0)):
    return Part(CAPSULE, (r, h, 0.0), (x, y, z), euler)


def _ell(a, b, c, x=0.0, y=0.0, z=0.0, euler=(0.0, 0.0, 0.0)):
    return Part(ELLIPSOID, (a, b, c), (x, y, z), euler)


_Y = (np.pi / 2, 0.0, 0.0)  # a cylinder/capsule along the object's y axis
_X = (0.0, np.pi / 2, 0.0)  # ... along x


def _banana() -> tuple[Part, ...]:
    """Four capsules on an arc of radius 0.12 m: about 0.19 m long, 34 mm thick."""
    parts = []
    for angle in np.linspace(-0.6, 0.6, 4):
        parts.append(
            _cap(
                0.017, 0.022, x=0.12 * np.sin(angle), z=0.12 * (1 - np.cos(angle)), euler=(0.0, np.pi / 2 + angle, 0.0)
            )
        )
    return tuple(parts)


#: The 24 classes; their order is the label order of the dataset.
CLASSES: tuple[ObjectClass, ...] = (
    # scenes/bolt_nut.xml: M16 x 80 hex bolt, nut at 77.5 mm (13 mm high)
    ObjectClass(
        "nut_bolt",
        (_cyl(0.0132, 0.005, 0.005), _cyl(0.008, 0.04, 0.05), _cyl(0.0132, 0.0065, 0.0775)),
        radius=0.0132,
        grasp_depth=0.0065,
    ),
    # scenes/marker_cap.xml: barrel 19 mm x 120 mm, cap 21 mm x 50 mm on top
    ObjectClass("marker_cap", (_cyl(0.0095, 0.06, 0.06), _cyl(0.0105, 0.025, 0.145)), radius=0.0105, grasp_depth=0.025),
    ObjectClass("mug", (_cyl(0.041, 0.048), _box(0.006, 0.012, 0.035, x=0.05))),
    ObjectClass("bottle", (_cyl(0.035, 0.085), _cyl(0.014, 0.03, 0.11), _cyl(0.016, 0.008, 0.145))),
    ObjectClass("can", (_cyl(0.033, 0.061),)),
    ObjectClass("cup", (_cyl(0.028, 0.018, -0.018), _cyl(0.036, 0.018, 0.018))),
    ObjectClass("bowl", (_cyl(0.05, 0.012, -0.02), _cyl(0.075, 0.022, 0.012))),
    ObjectClass("cereal_box", (_box(0.095, 0.035, 0.15),)),
    ObjectClass("book", (_box(0.1, 0.075, 0.015),)),
    ObjectClass("ball", (Part(SPHERE, (0.06, 0.0, 0.0)),)),
    ObjectClass("apple", (_ell(0.04, 0.04, 0.036), _cyl(0.003, 0.008, 0.04))),
    ObjectClass("banana", _banana()),
    ObjectClass("screwdriver", (_cyl(0.015, 0.05, 0.05), _cyl(0.0035, 0.05, 0.15))),
    ObjectClass("hammer", (_cyl(0.014, 0.15, 0.15), _box(0.06, 0.016, 0.016, z=0.31))),
    ObjectClass(
        "wrench", (_box(0.008, 0.004, 0.08), _cyl(0.018, 0.004, 0.09, euler=_Y), _cyl(0.016, 0.004, -0.09, euler=_Y))
    ),
    ObjectClass("spoon", (_box(0.007, 0.002, 0.065), _ell(0.018, 0.006, 0.026, z=0.09))),
    ObjectClass("toothbrush", (_box(0.007, 0.008, 0.08), _box(0.006, 0.012, 0.013, y=0.008, z=0.07))),
    ObjectClass(
        "scissors",
        (
            _box(0.006, 0.003, 0.07, euler=(0.0, 0.25, 0.0)),
            _box(0.006, 0.003, 0.07, y=0.005, euler=(0.0, -0.25, 0.0)),
            _cyl(0.02, 0.004, -0.08, x=-0.022, euler=_Y),
            _cyl(0.02, 0.004, -0.08, x=0.022, euler=_Y),
        ),
    ),
    ObjectClass("tape_roll", (_cyl(0.05, 0.024),)),
    ObjectClass("sponge", (_box(0.055, 0.035, 0.02),)),
    ObjectClass("remote", (_box(0.022, 0.012, 0.09),)),
    ObjectClass("phone", (_box(0.036, 0.004, 0.075),)),
    ObjectClass("glasses_case", (_cap(0.028, 0.05, euler=_X),)),
    ObjectClass("mouse", (_ell(0.032, 0.02, 0.06),)),
)

CLASS_NAMES: tuple[str, ...] = tuple(c.name for c in CLASSES)


def object_class(name: str) -> ObjectClass | None:
    """The class called ``name``, or None."""
    return next((c for c in CLASSES if c.name == name), None)


def add_object(body: mujoco.MjsBody, cls: ObjectClass, rgba=(0.7, 0.7, 0.7, 1.0)) -> None:
    """Add the geoms of ``cls`` to ``body`` (visual only: no collisions)."""
    for i, part in enumerate(cls.parts):
        quat = np.zeros(4)
        mujoco.mju_euler2Quat(quat, np.asarray(part.euler, dtype=float), "xyz")
        body.add_geom(
            name=f"{cls.name}_{i}",
            type=part.type,
            size=list(part.size),
            pos=list(part.pos),
            quat=list(quat),
            contype=0,
            conaffinity=0,
            rgba=list(rgba),
        )
