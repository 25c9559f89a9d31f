"""geometry.py: closest points between segments (against hand-computed cases, parallel, crossing and degenerate
segments, and a brute-force search over the segments' parameters) and geoms as capsules."""

import mujoco
import numpy as np
import pytest

from isot_cli.geometry import geom_capsule, segment_closest_points


def distance(p1, q1, p2, q2):
    a, b = segment_closest_points(p1, q1, p2, q2)
    return np.linalg.norm(b - a, axis=-1)


def parameter(p, q, x):
    """Where ``x`` lies along [p, q] (0 at p, 1 at q) and how far it is from the segment's line."""
    d = q - p
    s = np.einsum("...i,...i->...", x - p, d) / np.maximum(np.einsum("...i,...i->...", d, d), 1e-300)
    return s, np.linalg.norm(p + s[..., None] * d - x, axis=-1)


def brute_force(p1, q1, p2, q2, n: int = 101) -> np.ndarray:
    """The least distance over an n x n grid of the two segments' parameters, per pair."""
    s = np.linspace(0.0, 1.0, n)
    x = p1[:, None, :] + s[None, :, None] * (q1 - p1)[:, None, :]  # (N, n, 3)
    y = p2[:, None, :] + s[None, :, None] * (q2 - p2)[:, None, :]
    return np.linalg.norm(x[:, :, None, :] - y[:, None, :, :], axis=-1).min(axis=(1, 2))


def test_segment_closest_points_hand_computed():
    a, b = segment_closest_points(
        np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.5, 1.0, -1.0]), np.array([0.5, 1.0, 1.0])
    )
    np.testing.assert_allclose(a, [0.5, 0, 0])
    np.testing.assert_allclose(b, [0.5, 1.0, 0])
    a, b = segment_closest_points(
        np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([2.0, 1.0, 0]), np.array([3.0, 1.0, 0])
    )
    np.testing.assert_allclose(a, [1.0, 0, 0])
    np.testing.assert_allclose(b, [2.0, 1.0, 0])


def test_crossing_segments_meet_where_they_cross():
    a, b = segment_closest_points([-1.0, 0.2, 0.3], [1.0, 0.2, 0.3], [0.4, -1.0, 0.3], [0.4, 2.0, 0.3])
    np.testing.assert_allclose(a, [0.4, 0.2, 0.3], atol=1e-15)
    np.testing.assert_allclose(b, [0.4, 0.2, 0.3], atol=1e-15)
    a, b = segment_closest_points([0.0, 0, 0], [1.0, 1, 1], [1.0, 0, 0], [0.0, 1, 1])  # the diagonals of a cube
    np.testing.assert_allclose(a, [0.5, 0.5, 0.5], atol=1e-15)
    np.testing.assert_allclose(b, [0.5, 0.5, 0.5], atol=1e-15)


@pytest.mark.parametrize("shift, gap", [(0.3, 0.5), (-0.4, 0.5), (1.5, np.hypot(0.5, 0.5)), (-2.0, np.hypot(1.0, 0.5))])
def test_parallel_segments(shift, gap):
    """Overlapping parallel segments are the line distance apart (any pair of facing points is closest); disjoint
    ones meet at their nearest ends. Same and opposite directions."""
    p1, q1 = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    for p2, q2 in (
        (np.array([shift, 0.5, 0]), np.array([shift + 1.0, 0.5, 0])),
        (np.array([shift + 1.0, 0.5, 0]), np.array([shift, 0.5, 0])),
    ):
        a, b = segment_closest_points(p1, q1, p2, q2)
        assert np.linalg.norm(b - a) == pytest.approx(gap, abs=1e-12)
        for p, q, x in ((p1, q1, a), (p2, q2, b)):  # both points lie on their segments
            s, off = parameter(p, q, x)
            assert -1e-12 <= s <= 1 + 1e-12 and off < 1e-12


def test_degenerate_segments_are_points():
    point, other = np.array([0.3, 0.4, 0.0]), np.array([2.0, 0.0, 0.0])
    a, b = segment_closest_points(point, point, other, other)  # two points
    np.testing.assert_array_equal(a, point)
    np.testing.assert_array_equal(b, other)
    p, q = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    for x, nearest in (([0.3, 0.4, 0.0], [0.3, 0, 0]), ([-1.0, 1.0, 0.0], [0, 0, 0]), ([3.0, 0.0, 1.0], [1, 0, 0])):
        x = np.array(x)
        a, b = segment_closest_points(x, x, p, q)  # a point and a segment, either way round
        np.testing.assert_allclose(a, x)
        np.testing.assert_allclose(b, nearest, atol=1e-15)
        a, b = segment_closest_points(p, q, x, x)
        np.testing.assert_allclose(a, nearest, atol=1e-15)
        np.testing.assert_allclose(b, x)


def test_random_segments_match_a_brute_force_search():
    """Random pairs, some made parallel, nearly parallel (1e-7 rad), crossing or degenerate: the closest points
    lie on their segments, their distance is the least one (never above the brute-force grid's, which is within its
    resolution of the truth), and no small move along either segment brings them closer (the squared distance is
    convex in the two parameters: a local minimum is the minimum)."""
    rng = np.random.default_rng(3)
    n = 400  # 210 generic pairs after the special ones
    p1, q1, p2 = (rng.normal(size=(n, 3)) for _ in range(3))
    q2 = p2 + rng.normal(size=(n, 3))
    q2[:50] = p2[:50] + 0.7 * (q1[:50] - p1[:50])  # parallel
    tilt = np.cross(q1[50:100] - p1[50:100], rng.normal(size=(50, 3)))
    tilt *= 1e-7 / np.linalg.norm(tilt, axis=1, keepdims=True)
    q2[50:100] = (
        p2[50:100] + (q1[50:100] - p1[50:100]) + tilt * np.linalg.norm(q1[50:100] - p1[50:100], axis=1, keepdims=True)
    )  # nearly parallel
    middle = 0.5 * (p1[100:150] + q1[100:150])
    p2[100:150], q2[100:150] = middle - 0.5 * (q2[100:150] - p2[100:150]), middle + 0.5 * (q2[100:150] - p2[100:150])
    q1[150:175] = p1[150:175]  # points
    q2[165:190] = p2[165:190]
    a, b = segment_closest_points(p1, q1, p2, q2)
    assert a.shape == b.shape == (n, 3)
    found = np.linalg.norm(b - a, axis=1)
    for p, q, x in ((p1, q1, a), (p2, q2, b)):
        s, off = parameter(p, q, x)
        assert np.all((s >= -1e-9) & (s <= 1 + 1e-9) & (off < 1e-9))
    grid = brute_force(p1, q1, p2, q2)
    tolerance = np.full(n, 1e-12)
    tolerance[50:100] = 1e-6  # taken as parallel: off by up to the tilt times the length (Ericson's fallback)
    assert np.all(found <= grid + tolerance)
    length = np.maximum(np.linalg.norm(q1 - p1, axis=1), np.linalg.norm(q2 - p2, axis=1))
    assert np.all(grid - found <= length / 100)
    np.testing.assert_allclose(found[100:150], 0.0, atol=1e-12)  # crossing
    s1, _ = parameter(p1, q1, a)
    s2, _ = parameter(p2, q2, b)
    for h in (1e-4, -1e-4):
        for ds, dt in ((h, 0.0), (0.0, h)):
            x = p1 + np.clip(s1 + ds, 0, 1)[:, None] * (q1 - p1)
            y = p2 + np.clip(s2 + dt, 0, 1)[:, None] * (q2 - p2)
            assert np.all(np.linalg.norm(y - x, axis=1) >= found - tolerance)
    for i in (0, 60, 120, 160, 170, 180, 399):  # the batch computes what one pair at a time does
        one = segment_closest_points(p1[i], q1[i], p2[i], q2[i])
        np.testing.assert_array_equal(one[0], a[i])
        np.testing.assert_array_equal(one[1], b[i])


def test_a_box_covers_its_corners_as_a_capsule():
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.025, 0.1, 0.03], pos=[0.1, 0, 0])
    model = spec.compile()
    start, end, radius = geom_capsule(model, 0)
    corners = np.array([[0.1 + sx * 0.025, sy * 0.1, sz * 0.03] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    a, b = segment_closest_points(np.tile(start, (8, 1)), np.tile(end, (8, 1)), corners, corners)
    assert np.all(np.linalg.norm(b - a, axis=1) <= radius + 1e-12)
    assert radius == pytest.approx(np.hypot(0.025, 0.03)) and np.linalg.norm(end - start) == pytest.approx(0.2)
