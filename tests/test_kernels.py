"""The kernels: the compiled module is built from the source next to it, and the numpy module (the path without a C
compiler) has its API and agrees with it, kernel by kernel, on seeded random and edge-case inputs, within the
tolerances _kernels_numpy documents; the loader's choice (ISOT_KERNELS) and a trial on the numpy path end to end.
Each kernel is also tested with the module isot chose against the numpy formulation it replaced (test_qp,
test_compiler, test_constraints, test_tasks, test_geometry, test_tactile, test_contacts, test_detection)."""

from __future__ import annotations

import ast
import hashlib
import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import random_qps

from isot_cli import _kernels_numpy as numpy_kernels
from isot_cli import constants as C

try:
    from isot_cli import _kernels as compiled_kernels
except ImportError:  # not built: the comparisons skip
    compiled_kernels = None

STUB = Path(numpy_kernels.__file__).with_name("_kernels.pyi")
#: _kernels_numpy's documented agreement (its module docstring, docs/performance.md)
ROWS = 1e-12  # x max(1, the largest entry)
TACTILE = 1e-9  # x max(1 N, the largest force); D to 1e-12 m
BASIS = 1e-10
QP = 1e-8  # x max(1, |x|_inf)


@pytest.fixture
def compiled():
    if compiled_kernels is None:
        pytest.skip("the compiled kernels (isot_cli._kernels) are not built")
    return compiled_kernels


def both(name: str, compiled, *args) -> tuple:
    """Kernel ``name`` of each module on copies of ``args``: (what it returned, its arguments after the call) for
    each."""
    results = []
    for module in (compiled, numpy_kernels):
        copies = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        results.append((getattr(module, name)(*copies), copies))
    return results[0], results[1]


def assert_near(actual: np.ndarray, expected: np.ndarray, tolerance: float) -> None:
    """|actual - expected| <= tolerance x max(1, |expected|_inf) element-wise, NaN where NaN."""
    scale = max(1.0, float(np.nanmax(np.abs(expected)))) if np.size(expected) else 1.0
    np.testing.assert_allclose(actual, expected, rtol=0.0, atol=tolerance * scale)


def rotations(rng: np.random.Generator, count: int) -> np.ndarray:
    """Random rotation matrices (count, 3, 3), by MuJoCo's quaternion to matrix."""
    out = np.empty((count, 9))
    for row in out:
        quat = rng.normal(size=4)
        mujoco.mju_quat2Mat(row, quat / np.linalg.norm(quat))
    return out.reshape(count, 3, 3)


# The API ----------------------------------------------------------------------------------------------------


def test_the_compiled_module_is_built_from_this_source(compiled):
    source = Path(compiled.__file__).with_name("_kernels.c")
    if not source.is_file():
        pytest.skip("an installed build: its source is not next to it")
    assert compiled.SOURCE_SHA256 == hashlib.sha256(source.read_bytes()).hexdigest(), (
        "isot_cli/_kernels.c changed since the module was built: pip install -e . (or scripts/bootstrap.sh)"
    )


def stub() -> tuple[dict[str, list[str]], set[str]]:
    """The stub's functions (name -> parameter names) and constants."""
    tree = ast.parse(STUB.read_text())
    functions = {node.name: [a.arg for a in node.args.args] for node in tree.body if isinstance(node, ast.FunctionDef)}
    constants = {node.target.id for node in tree.body if isinstance(node, ast.AnnAssign)}
    return functions, constants


def test_the_numpy_module_has_the_stubs_api():
    functions, constants = stub()
    assert len(functions) == 12 and "SOURCE_SHA256" in constants
    defined = {
        name
        for name, value in vars(numpy_kernels).items()
        if inspect.isfunction(value) and value.__module__ == numpy_kernels.__name__ and not name.startswith("_")
    }
    assert defined == set(functions)
    assert {name for name in vars(numpy_kernels) if name.isupper() and not name.startswith("_")} == constants
    for name, parameters in functions.items():
        assert list(inspect.signature(getattr(numpy_kernels, name)).parameters) == parameters, name
    assert numpy_kernels.SOURCE_SHA256 is None


def test_the_numpy_modules_constants_are_the_compiled_ones(compiled):
    _, constants = stub()
    for name in constants - {"SOURCE_SHA256"}:
        assert getattr(numpy_kernels, name) == getattr(compiled, name), name
    assert {name for name in dir(compiled) if not name.startswith("_")} == set(stub()[0]) | constants


# The QPs ------------------------------------------------------------------------------------------------------


def assert_same_qp(compiled, A, b, rho, G, h, n) -> int:
    (status, (*_, x)), (expected_status, (*_, expected)) = both("solve", compiled, A, b, rho, G, h, np.empty(n))
    assert status == expected_status
    if status == compiled.SOLVED:
        assert_near(x, expected, QP)
    return status


def test_solve_agrees(compiled):
    rng = np.random.default_rng(21)
    statuses = [assert_same_qp(compiled, A, b, 1e-6, G, h, A.shape[1]) for A, b, G, h in random_qps(rng, 600)]
    assert statuses.count(compiled.SOLVED) > 400 and statuses.count(compiled.INFEASIBLE) > 50
    for rho in (1e-3, 1.0):  # better conditioned: closer
        for A, b, G, h in random_qps(rng, 100):
            assert_same_qp(compiled, A, b, rho, G, h, A.shape[1])


def test_solve_agrees_on_the_edge_cases(compiled):
    rng = np.random.default_rng(22)
    A, b = rng.normal(size=(3, 5)), rng.normal(size=3)  # fewer rows than variables: the dual least squares
    box = np.vstack([np.eye(5), -np.eye(5)])
    cases = [
        (A, b, 1e-6, box, np.full(10, 0.05)),  # the dual least squares, then the active set
        (A, b, 0.0, box, np.full(10, 0.05)),  # ... without regularization: not convex
        (A, b, 0.0, None, None),  # the dual system alone is fine
        (None, None, 1e-3, box, np.concatenate([-np.ones(5), np.full(5, 2.0)])),  # x >= 1 with only rho
        (np.ones((1, 1)), np.zeros(1), 1e-6, np.array([[1.0], [-1.0]]), np.array([-1.0, -1.0])),  # infeasible
        (np.zeros((1, 2)), np.zeros(1), 0.0, np.ones((1, 2)), -np.ones(1)),  # not convex
        (np.eye(2), np.array([np.nan, 1.0]), 1e-6, np.eye(2), np.zeros(2)),  # NaN cost: not convex
        (np.eye(2), np.ones(2), 1e-6, np.eye(2), np.array([0.0, np.nan])),  # NaN bound: infeasible
        (np.eye(2), np.ones(2), 1e-6, np.vstack([np.eye(2), np.eye(2)]), np.zeros(4)),  # duplicated rows
        (np.eye(3), np.ones(3), 1e-6, np.eye(3), np.ones(3)),  # the least squares on the bounds exactly
    ]
    statuses = [assert_same_qp(compiled, *case, 5 if case[0] is None else case[0].shape[1]) for case in cases]
    assert statuses == [0, 2, 0, 0, 1, 2, 2, 1, 0, 0]


def test_level_agrees(compiled):
    # A level's least squares kept, or its reduced QP under an active box and general rows, in a basis of a
    # level above's null space, or the identity.
    rng = np.random.default_rng(23)
    n, qps = 7, 0
    for trial in range(300):
        above = rng.normal(size=(int(rng.integers(1, 5)), n))
        Z = np.linalg.svd(above)[2][len(above) :].T.copy() if trial % 3 else np.eye(n)
        J = rng.normal(size=(int(rng.integers(1, 4)), n))
        v = 2.0 * rng.normal(size=len(J))
        base = 0.2 * rng.normal(size=n)
        G = np.vstack([np.eye(n), -np.eye(n), rng.normal(size=(4, n))])
        h = G @ base + np.concatenate([np.full(2 * n, 0.3), rng.exponential(0.3, size=4)])
        if trial % 4 == 0:
            G[0] = above[0] @ Z @ Z.T * 1e-9  # a row the levels above decided
        arguments = (J, v, base, Z, 1e-6, G, h, 1e-6, 1e-6, np.empty(n))
        (status, (*_, out)), (expected, (*_, reference)) = both("level", compiled, *arguments)
        assert status == expected
        if status == compiled.SOLVED:
            assert_near(out, reference, QP)
            qps += int(np.isclose(G @ reference, h + 1e-6, rtol=0.0, atol=1e-8).any())  # a row at its bound
    assert qps > 50  # the reduced QPs, not only the least squares


def null_bases(compiled, J, Z):
    n = J.shape[1]
    (k, (*_, out)), (expected, (*_, reference)) = both("null_within", compiled, J, Z, 1e-9, np.zeros(n * n))
    assert k == expected
    return out[: n * k].reshape(n, k), reference[: n * k].reshape(n, k)


def test_null_within_agrees(compiled):
    # Rank-deficient, tall, wide and zero matrices, with and without an orthonormal basis to stay within: the
    # same rank and the same basis.
    rng = np.random.default_rng(24)
    for trial in range(600):
        n, m = int(rng.integers(1, 8)), int(rng.integers(1, 10))
        rank = int(rng.integers(0, min(m, n) + 1))
        J = rng.normal(size=(m, rank)) @ rng.normal(size=(rank, n)) if rank else np.zeros((m, n))
        Z = np.linalg.qr(rng.normal(size=(n, n)))[0][:, : int(rng.integers(1, n + 1))].copy() if trial % 2 else None
        basis, reference = null_bases(compiled, J, Z)
        assert_near(basis, reference, BASIS)


def test_null_within_spans_the_same_space_where_pivots_tie(compiled):
    # Identity rows and rows of an orthogonal matrix: every column of M^T has norm 1 and round-off picks the pivot
    # (and LAPACK's reflector of a zero leading entry has the other sign), so the bases may differ by a rotation
    # of the same null space (which the levels' QPs do not see): the same rank and projector.
    rng = np.random.default_rng(25)
    for n in range(1, 8):
        for m in range(1, n + 1):
            J = np.eye(n)[rng.permutation(n)[:m]]
            for Z in (None, np.linalg.qr(rng.normal(size=(n, n)))[0]):
                basis, reference = null_bases(compiled, J, Z)
                assert_near(basis @ basis.T, reference @ reference.T, BASIS)


# The joint box ------------------------------------------------------------------------------------------------


def test_joint_box_is_bit_for_bit(compiled):
    # States inside and beyond the stops, at rest (signed zeros) and fast, empty boxes where braking wins.
    rng = np.random.default_rng(26)
    n, empty = 7, 0
    for trial in range(500):
        stops = rng.uniform(0.5, 2.5, size=(2, n))
        P = np.vstack(
            [
                stops,
                3.0 * (stops + rng.uniform(0.0, 0.2, size=(2, n))),
                np.full(n, 3.0),
                2.0 * rng.uniform(5.0, 20.0, n),
                rng.uniform(1.0, 2.6, n),
                rng.uniform(1e3, 8e3, n),
                rng.uniform(5.0, 20.0, n),
                rng.uniform(1e3, 8e3, n),
            ]
        )
        q = rng.uniform(-3.0, 3.0, n)
        if trial % 5 == 0:
            q[:3] = [stops[0, 0], -stops[1, 1], 0.0]  # at the stops exactly
        velocity = rng.normal(0.0, [0.0, 0.05, 1.0, 3.0][trial % 4], n)
        acceleration = rng.normal(0.0, [0.0, 5.0, 50.0][trial % 3], n)
        arguments = (q, velocity, acceleration, (0.001, 0.002)[trial % 2], P, np.empty((2, n)), np.empty(2 * n))
        (_, (*_, bounds, ceiling)), (_, (*_, expected_bounds, expected_ceiling)) = both(
            "joint_box", compiled, *arguments
        )
        assert bounds.tobytes() == expected_bounds.tobytes() and ceiling.tobytes() == expected_ceiling.tobytes()
        empty += int((bounds[0] == bounds[1]).any())
    assert empty > 20  # the braking branch


# Distances ----------------------------------------------------------------------------------------------------


def segments(rng: np.random.Generator, count: int) -> tuple[np.ndarray, ...]:
    """Random segment pairs, some parallel, nearly parallel, crossing, degenerate (points) or the same."""
    p1, q1, p2 = (rng.normal(size=(count, 3)) for _ in range(3))
    q2 = p2 + rng.normal(size=(count, 3))
    q2[:40] = p2[:40] + 0.7 * (q1[:40] - p1[:40])  # parallel
    q2[40:60] = p2[40:60] + (q1[40:60] - p1[40:60]) + 1e-7 * rng.normal(size=(20, 3))  # nearly parallel
    middle = 0.5 * (p1[60:90] + q1[60:90])
    p2[60:90], q2[60:90] = middle - 0.5 * (q2[60:90] - p2[60:90]), middle + 0.5 * (q2[60:90] - p2[60:90])
    q1[90:110] = p1[90:110]  # points
    q2[100:120] = p2[100:120]
    p2[120:130], q2[120:130] = p1[120:130], q1[120:130]  # the same segment
    return p1, q1, p2, q2


def test_closest_points_agree(compiled):
    rng = np.random.default_rng(27)
    arguments = (*segments(rng, 400), np.empty((400, 3)), np.empty((400, 3)))
    (_, (*_, first, second)), (_, (*_, expected_first, expected_second)) = both("closest_points", compiled, *arguments)
    np.testing.assert_array_equal(first, expected_first)  # bit for bit, the sign of a zero aside
    np.testing.assert_array_equal(second, expected_second)


def capsule_scene(rng: np.random.Generator, bodies: int = 4, capsules: int = 9, obstacles: int = 6):
    """Bodies' frames, capsules on them and obstacles around them (one obstacle on a capsule's segment: the
    normal's +z), as HumanDistanceConstraint packs them."""
    frames = np.column_stack([rotations(rng, bodies).reshape(bodies, 9), rng.uniform(-0.5, 0.5, (bodies, 3))])
    start, end = rng.normal(0.0, 0.1, (capsules, 3)), rng.normal(0.0, 0.1, (capsules, 3))
    radius = rng.uniform(0.02, 0.08, capsules)
    bound = 0.5 * np.linalg.norm(end - start, axis=1) + radius
    table = np.column_stack([rng.integers(0, bodies, capsules), start, end, radius, bound])
    first, second = rng.uniform(-0.6, 0.6, (obstacles, 3)), rng.uniform(-0.6, 0.6, (obstacles, 3))
    body = int(table[0, 0])
    rotation, position = frames[body, :9].reshape(3, 3), frames[body, 9:]
    first[0], second[0] = position + rotation @ start[0], position + rotation @ end[0]
    human_radius = rng.uniform(0.03, 0.1, obstacles)
    human_bound = 0.5 * np.linalg.norm(second - first, axis=1) + human_radius
    return frames, table, np.column_stack([first, second, human_radius, human_bound])


def test_capsule_pairs_and_distance_rows_agree(compiled):
    rng = np.random.default_rng(28)
    kept = 0
    for trial in range(60):
        frames, capsules, obstacles = capsule_scene(rng)
        within = [0.05, 0.2, 0.5, np.inf][trial % 4]
        out = np.empty((len(capsules) * len(obstacles), compiled.PAIR_COLUMNS))
        (k, (*_, pairs)), (expected, (*_, reference)) = both(
            "capsule_pairs", compiled, frames, capsules, obstacles, within, out
        )
        assert k == expected
        np.testing.assert_array_equal(pairs[:k], reference[:k])  # bit for bit, the sign of a zero aside
        kept += k
        jacobians, origins = rng.normal(size=(6 * len(frames), 7)), frames[:, 9:].copy()
        (_, (*_, rows)), (_, (*_, expected_rows)) = both(
            "distance_rows", compiled, reference[:k], jacobians, origins, np.empty((k, 7))
        )
        np.testing.assert_array_equal(rows, expected_rows)
    assert kept > 200
    frames, capsules, obstacles = capsule_scene(rng)
    for module in (compiled, numpy_kernels):
        assert module.capsule_pairs(frames, capsules, obstacles, np.inf, out) == len(capsules) * len(obstacles)
        assert out[0, 9:12].tolist() == [0.0, 0.0, 1.0]  # capsule 0 meets obstacle 0: the normal is +z
    capsules[3, 0] = len(frames)
    for module in (compiled, numpy_kernels):
        with pytest.raises(ValueError, match="a body index outside frames"):
            module.capsule_pairs(frames, capsules, obstacles, np.inf, out)
        with pytest.raises(ValueError, match="a body index outside origins"):
            module.distance_rows(out[:1], np.zeros((0, 7)), np.zeros((0, 3)), np.empty((1, 7)))


def test_damper_agrees(compiled):
    rng = np.random.default_rng(29)
    active = 0
    for _ in range(200):
        k, n = int(rng.integers(0, 12)), 7
        rows, distances = rng.normal(size=(k, n)), rng.uniform(-0.05, 0.6, k)
        q0 = rng.normal(size=n)
        q = q0 + rng.normal(0.0, 0.01, n)
        arguments = (rows, distances, q, q0, 0.4, 0.1, 5.0, np.empty((k, n)), np.empty(k))
        (count, (*_, out_rows, bound)), (expected, (*_, reference_rows, reference_bound)) = both(
            "damper", compiled, *arguments
        )
        assert count == expected
        np.testing.assert_array_equal(out_rows[:count], reference_rows[:count])
        assert_near(bound[:count], reference_bound[:count], ROWS)
        active += count
    assert active > 300


# Pose tasks ---------------------------------------------------------------------------------------------------


def test_pose_rows_agree(compiled):
    # Random poses and references (every branch of mju_mat2Quat, both hemispheres of the error's quaternion), near
    # and far (the caps active), every mask, both orientation frames.
    rng = np.random.default_rng(30)
    for trial in range(400):
        rotation, desired = rotations(rng, 2)
        quat_d = np.empty(4)
        mujoco.mju_mat2Quat(quat_d, desired.ravel())
        reference = np.concatenate([rng.normal(0.0, 0.3, 3), quat_d, desired.ravel(), rng.normal(0.0, 0.2, 6)])
        selected = rng.integers(0, 2, 6).astype(float)
        settings = np.array([3.0, [0.05, np.inf][trial % 2], [0.3, 10.0][trial % 3 == 0], float(trial // 2 % 2)])
        k, n = int(selected.sum()), 7
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rotation.ravel())
        arguments = (rng.normal(0.0, 0.3, 3), quat, rng.normal(size=(6, n)), reference, selected, settings)
        outputs = (np.empty((k, n)), np.empty(k), np.empty(k))
        (count, (*_, J, rate, error)), (expected, (*_, J_ref, rate_ref, error_ref)) = both(
            "pose_rows", compiled, *arguments, *outputs
        )
        assert count == expected == k
        for ours, theirs in ((J, J_ref), (rate, rate_ref), (error, error_ref)):
            assert_near(ours, theirs, ROWS)


# Perception ---------------------------------------------------------------------------------------------------

CONTACT_SCENE = """
<mujoco>
  <option cone="{cone}"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="block" pos="0 0 0.06" euler="3 2 0">
      <freejoint/>
      <geom name="pad0" type="box" size="0.05 0.04 0.03"/>
      <geom name="pad1" type="sphere" pos="0.04 0 -0.03" size="0.02"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_pad_contacts_are_bit_for_bit(compiled):
    # MuJoCo's own strided contact fields, elliptic cones (the constraint rows read) and pyramidal ones (the
    # forces given); then synthetic contacts: geoms outside the table, no rows, dim 1 and rows past efc_force.
    for cone in ("elliptic", "pyramidal"):
        model = mujoco.MjModel.from_xml_string(CONTACT_SCENE.format(cone=cone))
        data = mujoco.MjData(model)
        for _ in range(150):
            mujoco.mj_step(model, data)
        assert data.ncon >= 2
        pair_pad = np.full((model.ngeom, model.ngeom), -1, np.int32)
        pair_pad[0, 1] = pair_pad[1, 0] = 0
        pair_pad[0, 2] = pair_pad[2, 0] = 1
        forces = np.empty((data.ncon, 6))
        for i, row in enumerate(forces):
            mujoco.mj_contactForce(model, data, i, row)
        given = None if cone == "elliptic" else np.ascontiguousarray(forces[:, :3])
        contact = data.contact
        arguments = (contact.geom, pair_pad, contact.efc_address, contact.dim, data.efc_force, contact.frame)
        (_, (*_, out)), (_, (*_, expected)) = both(
            "pad_contacts", compiled, *arguments, contact.pos, given, np.empty((2, 7))
        )
        assert out.tobytes() == expected.tobytes() and out[:, 0].min() > 0.0
    rng = np.random.default_rng(31)
    ncon, ngeom, nefc = 40, 6, 50
    geom = rng.integers(-1, ngeom + 1, (ncon, 2)).astype(np.int32)
    pair_pad = rng.integers(-1, 4, (ngeom, ngeom)).astype(np.int32)
    address = rng.integers(-1, nefc, ncon).astype(np.int32)
    dim = rng.choice(np.array([1, 3, 4], np.int32), ncon)
    frame, pos = rng.normal(size=(ncon, 9)), rng.normal(size=(ncon, 3))
    for given in (None, rng.normal(size=(ncon, 3))):
        arguments = (geom, pair_pad, address, dim, rng.normal(size=nefc), frame, pos, given, np.empty((3, 7)))
        (_, (*_, out)), (_, (*_, expected)) = both("pad_contacts", compiled, *arguments)
        assert out.tobytes() == expected.tobytes()


def test_depth_cloud_is_bit_for_bit(compiled):
    # Zeros, NaN, infinity and depths at max_depth exactly (compared in float32), with and without the focus ball.
    rng = np.random.default_rng(32)
    for trial in range(20):
        depth = rng.uniform(0.0, 2.5, (48, 64)).astype(np.float32)
        depth[rng.random(depth.shape) < 0.1] = 0.0
        depth[0, :3] = [np.nan, np.inf, np.float32(1.7)]
        camera = np.concatenate([[60.0, 62.0, 31.5, 24.5, 1.7], rotations(rng, 1).ravel(), rng.normal(size=3)])
        box = np.concatenate([camera[14:] - 1.2, camera[14:] + 1.0])
        focus = None if trial % 2 else np.append(camera[14:] + rng.normal(0.0, 0.3, 3), 0.8)
        (k, (*_, out)), (expected, (*_, reference)) = both(
            "depth_cloud", compiled, depth, camera, box, focus, np.empty((depth.size, 3))
        )
        assert k == expected and k > 100
        assert out[:k].tobytes() == reference[:k].tobytes()


def test_tactile_agrees(compiled):
    # Two pads of 16 marker taxels, the sphere placed and the depths it gives (one pad untouched: D = 0), every
    # activation of the force map.
    rng = np.random.default_rng(33)
    grid = np.linspace(-3e-3, 3e-3, 4)
    taxels = np.array([(y, z) for y in grid for z in grid])
    pinv_t = np.ascontiguousarray(np.linalg.pinv(np.column_stack([-2.0 * taxels, np.ones(len(taxels))])).T)
    q, v0, radius = (taxels**2).sum(axis=1), 1e-3, np.array([5e-3, 5e-3])
    side, rest = np.array([1.0, -1.0]), np.array([[v0 - 4e-3, 0.0, 0.0], [v0 + 4e-3, 0.0, 0.0]])
    for trial in range(40):
        centres = rest + rng.normal(0.0, [3e-4, 5e-4, 5e-4], (2, 3))
        points = np.column_stack([np.full(len(taxels), v0), taxels])
        depths = radius[:, None] - np.linalg.norm(points[None] - centres[:, None], axis=2)
        if trial % 3 == 0:
            depths[1] = 0.0
        hidden = int(rng.integers(1, 9))
        layers = (
            rng.normal(0, 300.0, (3, hidden)),
            rng.normal(size=hidden),
            rng.normal(size=(hidden, 3)),
            rng.normal(size=3),
        )
        transform_t = rotations(rng, 2).reshape(2, 9)
        arguments = (depths, rotations(rng, 2).reshape(2, 9), pinv_t, q, radius, side, rest, transform_t, *layers, v0)
        (_, (*_, out)), (_, (*_, expected)) = both("tactile", compiled, *arguments, trial % 4, np.empty((2, 12)))
        np.testing.assert_allclose(out[:, :3], expected[:, :3], rtol=0.0, atol=1e-12)  # D [m]
        assert_near(out[:, 3:], expected[:, 3:], TACTILE)
        assert np.abs(expected[:, :3]).max() > 1e-4  # deflected
    for module in (compiled, numpy_kernels):
        with pytest.raises(ValueError, match="ACTIVATION"):
            module.tactile(*arguments, 7, np.empty((2, 12)))


# The loader ---------------------------------------------------------------------------------------------------

PROBE = """
import sys
if "block" in sys.argv:
    sys.modules["isot_cli._kernels"] = None  # as if it were not built
from isot_cli import kernels
print(kernels.IMPLEMENTATION, kernels.kernels.__name__)
print(kernels.REASON)
"""


def probe(setting: str | None, *arguments: str) -> subprocess.CompletedProcess:
    env = {key: value for key, value in os.environ.items() if key != "ISOT_KERNELS"}
    if setting is not None:
        env["ISOT_KERNELS"] = setting
    return subprocess.run([sys.executable, "-c", PROBE, *arguments], capture_output=True, text=True, env=env)


def test_isot_kernels_numpy_selects_the_numpy_module():
    result = probe("numpy")
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == ["numpy isot_cli._kernels_numpy", "ISOT_KERNELS=numpy"]


def test_without_the_compiled_module_the_numpy_one_is_chosen_and_compiled_cannot_be_forced():
    result = probe(None, "block")
    assert result.returncode == 0, result.stderr
    chosen, reason = result.stdout.splitlines()
    assert chosen == "numpy isot_cli._kernels_numpy" and "do not import" in reason and "pip install -e ." in reason
    forced = probe("compiled", "block")
    assert forced.returncode != 0
    assert "ImportError: ISOT_KERNELS=compiled, but isot_cli._kernels does not import" in forced.stderr
    assert "C compiler" in forced.stderr
    wrong = probe("fortran")
    assert wrong.returncode != 0 and "ISOT_KERNELS='fortran': 'compiled' or 'numpy'" in wrong.stderr


def test_the_compiled_module_is_chosen_when_built(compiled):
    for setting in (None, "", "compiled"):
        result = probe(setting)
        assert result.returncode == 0, result.stderr
        assert result.stdout.splitlines()[0] == "compiled isot_cli._kernels"


@pytest.mark.slow
def test_a_trial_runs_on_the_numpy_kernels(tmp_path):
    env = {**os.environ, "ISOT_KERNELS": "numpy", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    command = ["run", str(C.TASKS_DIR / "bolt_nut.yaml"), "--trials", "1", "--set", "perception.mode=ground_truth"]
    result = subprocess.run(
        [sys.executable, "-c", "from isot_cli.cli.app import main; main()", *command, "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    trial = json.loads((tmp_path / "r" / "trial_0000.json").read_text())
    assert trial["success"], trial["failure"]
    assert '"kernels": "numpy' in (tmp_path / "r" / "manifest.json").read_text()  # the run records the numpy path
