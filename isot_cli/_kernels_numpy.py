r"""isot's kernels in numpy: the functions and constants of the compiled module :mod:`isot_cli._kernels`
(``_kernels.c``, whose header comment documents each function; ``_kernels.pyi`` has their signatures), for an
installation without a C compiler; :mod:`isot_cli.kernels` chooses between the two.

The same names, arguments and conventions: results go into the caller's ``out`` arrays, a count or a status is
returned (``solve`` and ``level``: :data:`SOLVED`, :data:`INFEASIBLE`, :data:`NOT_CONVEX`, in the same cases).
Each function computes what the C computes, most of them operation for operation. The QPs are the exception: their
least squares is the same Cholesky solve (LAPACK's), and where it violates an inequality PlaCo's eiquadprog solves
the QP by the algorithm the C implements (Goldfarb and Idnani's dual active set), with its own round-off; the null
spaces are the same pivoted Householder QR, by LAPACK. Also different:

* The compiled module checks its arguments (float64, C-contiguous, shapes, at most :data:`MAX_N` variables) and
  raises ValueError; these functions assume such arguments and check only what would otherwise read the wrong rows
  (a body index outside ``frames`` or ``origins``, an unknown activation code: ValueError too). They have no size
  limit: :data:`MAX_N` is the compiled module's, kept for the API.
* :data:`SOURCE_SHA256` is None: these functions are not built from ``_kernels.c`` (the compiled module's is the
  sha256 of the source it was built from).
* Rows of ``out`` past the returned count are left as they were (the compiled module may have written there).

How closely they agree (tests/test_kernels.py checks each on seeded random and edge-case inputs; in parentheses the
largest difference measured there), on inputs that no round-off tips over a threshold (a pair exactly ``within``
apart, a damper exactly at ``activation``, a pivot between two columns of equal norms):

* ``joint_box``, ``pad_contacts``, ``depth_cloud``, ``closest_points``, ``capsule_pairs``, ``distance_rows``: bit
  for bit (the same operations in the same order; the sign of a zero aside for the last three).
* ``damper``, ``pose_rows``: to 1e-12 x max(1, the largest entry) (5e-16): numpy's matrix products sum in their
  own order.
* ``tactile``: D to 1e-12 m (1e-18 m), the forces to 1e-9 x max(1 N, the largest) (2e-15).
* ``null_within``: the same rank, the basis to 1e-10 (3e-15); where two columns tie it may be another orthonormal
  basis of the same null space (the levels' QPs are invariant under that rotation).
* ``solve``, ``level``: the same status, the solution to 1e-8 x max(1, |x|_inf) (8e-10 with a regularization of
  1e-6, 2e-13 with 1e-3).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
import placo
from scipy.linalg import lapack

from isot_cli.control.expressions import expression

SOLVED, INFEASIBLE, NOT_CONVEX = 0, 1, 2
#: The compiled module's largest number of variables (these functions have no limit).
MAX_N = 16
#: None: not built from ``_kernels.c`` (the compiled module's is the sha256 of the source it was built from).
SOURCE_SHA256: str | None = None
#: The rows of ``joint_box``'s parameters P (``_kernels.c``'s BoxParameter; ``constraints.box_parameters``).
_STOP_UPPER, _STOP_LOWER, _APPROACH_UPPER, _APPROACH_LOWER, _GAIN, _TWICE_DECELERATION = range(6)
_VELOCITY_BOUND, _VELOCITY_JERK, _ACCELERATION_LIMIT, _JERK_LIMIT, BOX_ROWS = range(6, 11)
#: The columns of ``capsule_pairs``' capsules (body, local start, local end, radius, bounding-sphere radius), its
#: obstacles (start, end, radius, bounding-sphere radius) and the pairs it writes (:func:`capsule_pairs`).
_CAPSULE_BODY, _CAPSULE_START, _CAPSULE_END, _CAPSULE_RADIUS, _CAPSULE_BOUND, CAPSULE_COLUMNS = 0, 1, 4, 7, 8, 9
_OBSTACLE_START, _OBSTACLE_END, _OBSTACLE_RADIUS, _OBSTACLE_BOUND, OBSTACLE_COLUMNS = 0, 3, 6, 7, 8
_PAIR_BODY, _PAIR_POINT, _PAIR_NORMAL, PAIR_COLUMNS = 1, 3, 9, 13
#: ``pose_rows``' reference (position, quaternion, rotation row-major, twist) and its settings.
_REFERENCE_QUAT, _REFERENCE_ROTATION, _REFERENCE_TWIST, REFERENCE_COLUMNS = 3, 7, 16, 22
_SETTING_GAIN, _SETTING_SPEED, _SETTING_ANGULAR_SPEED, _SETTING_TARGET_FRAME, SETTINGS = range(5)
#: ``pad_contacts``' columns: the normal force, the tangential force (3), the weighted position sum (3).
PAD_COLUMNS = 7
#: ``depth_cloud``'s camera: f_x, f_y, c_x, c_y, max_depth, R (9, row-major), l (3).
_CAMERA_FX, _CAMERA_FY, _CAMERA_CX, _CAMERA_CY, _CAMERA_MAX_DEPTH, _CAMERA_ROTATION = range(6)
_CAMERA_TRANSLATION, CAMERA_COLUMNS = 14, 17
#: ``tactile``'s hidden-layer activations and its columns: D, f^s, f^b, the tangential part of f^b (3 each).
ACTIVATION_IDENTITY, ACTIVATION_RELU, ACTIVATION_TANH, ACTIVATION_LOGISTIC = range(4)
TACTILE_COLUMNS = 12

#: The sign of each row of a joint box's ceiling [u; -l].
_SIGN = np.array([[1.0], [-1.0]])
_UP = np.array([0.0, 0.0, 1.0])


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The dot products of 3-vectors along the last axis, summed in the C's order."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


# The QPs ------------------------------------------------------------------------------------------------------


def _cholesky_solve(M: np.ndarray, c: np.ndarray) -> np.ndarray | None:
    """:math:`M^{-1} c` by the Cholesky factor of M (LAPACK's dposv), or None when M is not positive definite (or
    holds a NaN); c for an empty M."""
    if len(M) == 0:
        return c
    _, y, info = lapack.dposv(M, c)
    return y if info == 0 else None


def _least_squares(A: np.ndarray, b: np.ndarray, rho: float) -> tuple[np.ndarray | None, bool]:
    r"""The unconstrained minimizer :math:`x = (A^T A + \rho I)^{-1} A^T b` by the smaller system, the primal one
    or, with fewer rows than variables, the dual :math:`x = A^T (A A^T + \rho I)^{-1} b` (None when it is
    singular); and whether it was the primal one, whose success shows the Hessian :math:`A^T A + \rho I` positive
    definite."""
    m, n = A.shape
    if m < n:
        w = _cholesky_solve(A @ A.T + rho * np.eye(m), b)
        return (None if w is None else A.T @ w), False
    return _cholesky_solve(A.T @ A + rho * np.eye(n), A.T @ b), True


def _constrained(
    A: np.ndarray, b: np.ndarray, rho: float, G: np.ndarray, h: np.ndarray, x: np.ndarray, convex: bool
) -> int:
    r"""The QP's solution into x, which holds the least squares' minimizer (``convex``: the Hessian is known to be
    positive definite): x itself when it satisfies :math:`G x \le h` to round-off (:math:`10^{-12}(1 + |h_i|)`, as
    the C), else eiquadprog's (PlaCo's ``Problem``: Goldfarb and Idnani's dual active set from that minimizer,
    the algorithm the C implements). Statuses as the C's: NOT_CONVEX for a non-finite minimizer or an indefinite
    Hessian, INFEASIBLE for a NaN slack or when eiquadprog finds no (finite) solution."""
    if not np.isfinite(x).all():
        return NOT_CONVEX
    slack = h - G @ x
    undefined = bool(np.isnan(slack).any())
    if not undefined and (slack >= -1e-12 * (1.0 + np.abs(h))).all():
        return SOLVED
    if not convex and _cholesky_solve(A.T @ A + rho * np.eye(len(x)), np.zeros(len(x))) is None:
        return NOT_CONVEX
    if undefined:
        return INFEASIBLE
    problem = placo.Problem()
    variable = problem.add_variable(len(x))
    if len(A):
        problem.add_constraint(expression(A, -b) == 0).configure("soft", 1.0)
    problem.add_constraint(expression(G, -h) <= 0)
    problem.regularization = rho
    try:
        problem.solve()
    except RuntimeError:  # placo.QPError
        return INFEASIBLE
    solution = np.array(variable.value)
    if not np.isfinite(solution).all():
        return INFEASIBLE
    x[:] = solution
    return SOLVED


def solve(
    A: np.ndarray | None, b: np.ndarray | None, rho: float, G: np.ndarray | None, h: np.ndarray | None, x: np.ndarray
) -> int:
    r"""The minimizer x of :math:`\|A x - b\|^2 + \rho\|x\|^2` subject to :math:`G x \le h` (A or G None: no cost
    rows, no constraints): :func:`_least_squares`, then :func:`_constrained`."""
    n = len(x)
    A, b = (np.zeros((0, n)), np.zeros(0)) if A is None or b is None else (A, b)
    G, h = (np.zeros((0, n)), np.zeros(0)) if G is None or h is None else (G, h)
    minimizer, convex = _least_squares(A, b, rho)
    if minimizer is None:
        return NOT_CONVEX
    x[:] = minimizer
    return _constrained(A, b, rho, G, h, x, convex)


def _null_space(M: np.ndarray, tolerance: float) -> np.ndarray:
    r"""An orthonormal basis (n x k) of the null space of M (m x n): Householder QR with column pivoting of
    :math:`M^T = Q R P^T` (LAPACK's dgeqp3), the rank the count of leading :math:`|R_{ii}| >` ``tolerance``
    :math:`\max(1, |R_{00}|)`, the basis the last n - rank columns of the product of the first rank reflectors
    (dorgqr), as the C forms it (LAPACK goes on factoring what is left past the rank, round-off)."""
    n = M.shape[1]
    if len(M) == 0:
        return np.eye(n)
    factor, _, tau, _, _ = lapack.dgeqp3(np.array(M.T))
    diagonal = np.abs(np.diagonal(factor))
    threshold = tolerance * max(1.0, diagonal[0])
    rank = 0
    while rank < len(diagonal) and diagonal[rank] > threshold:
        rank += 1
    if rank == 0:
        return np.eye(n)
    reflectors = np.zeros((n, n))
    reflectors[:, :rank] = factor[:, :rank]
    return lapack.dorgqr(reflectors, tau[:rank])[0][:, rank:]


def null_within(J: np.ndarray, Z: np.ndarray | None, tolerance: float, out: np.ndarray) -> int:
    r""":math:`Z\,\mathrm{null}(J Z)` (Z None: the identity), the next level's basis in the lexicographic cascade,
    into ``out[:n*k]`` as n x k (row-major); returns k. :func:`_null_space` documents null()."""
    basis = _null_space(J, tolerance) if Z is None else Z @ _null_space(J @ Z, tolerance)
    out[: basis.size] = basis.ravel()
    return basis.shape[1]


def level(
    J: np.ndarray,
    v: np.ndarray,
    base: np.ndarray,
    Z: np.ndarray,
    rho: float,
    G: np.ndarray | None,
    h: np.ndarray | None,
    tolerance: float,
    relax: float,
    out: np.ndarray,
) -> int:
    r"""A lower level of the lexicographic cascade in z, :math:`\dot q = \dot q_{base} + Z z`, into ``out``: the
    least squares of :math:`\|J (\dot q_{base} + Z z) - v\|^2 + \rho\|z\|^2`, kept when :math:`G\dot q \le h +`
    ``relax``; otherwise the QP in z under :math:`G Z z \le h - G\dot q_{base} +` ``relax`` without the rows
    whose entries of :math:`G Z` all fall below ``tolerance`` (the levels above decided them)."""
    reduced, target = J @ Z, v - J @ base
    z, convex = _least_squares(reduced, target, rho)
    if z is None or not np.isfinite(z).all():
        return NOT_CONVEX
    out[:] = base + Z @ z
    if G is None or h is None or (G @ out <= h + relax).all():
        return SOLVED
    rows = G @ Z
    undecided = (np.abs(rows) > tolerance).any(axis=1)
    status = _constrained(reduced, target, rho, rows[undecided], (h - G @ base + relax)[undecided], z, convex)
    if status == SOLVED:
        out[:] = base + Z @ z
    return status


# The joint box ------------------------------------------------------------------------------------------------


def joint_box(
    q: np.ndarray, v: np.ndarray, a: np.ndarray, dt: float, P: np.ndarray, bounds: np.ndarray, ceiling: np.ndarray
) -> None:
    r"""The intersection of every stack's four joint boxes: their ceilings :math:`[u; -l]` (2 x n) as the
    constraints' ``ceiling``\ s compute them (constraints.py documents each), operation for operation, from their
    parameters P (BOX_ROWS x n); the state bounds (joint limits with braking, velocity) and the dynamic ones
    (acceleration, jerk) intersected, and where they do not meet, the dynamic bound nearest the state box
    (braking as hard as the dynamic limits allow). :math:`[l; u]` into ``bounds`` (2 x n), :math:`[u; -l]` into
    ``ceiling`` (2n)."""
    twice = P[_TWICE_DECELERATION]
    a_dt = 0.5 * twice * dt
    room = np.maximum(P[_STOP_UPPER : _STOP_LOWER + 1] - _SIGN * q, 0.0)
    braking = np.sqrt(a_dt * a_dt + twice * room) - a_dt
    approach = np.maximum(P[_APPROACH_UPPER : _APPROACH_LOWER + 1] - (P[_GAIN] * _SIGN) * q, 0.0)
    bound, j_dt2 = P[_VELOCITY_BOUND], P[_VELOCITY_JERK] * dt * dt
    signed = _SIGN * v
    step = np.sqrt(j_dt2 * j_dt2 + 2.0 * j_dt2 * np.maximum(bound - signed, 0.0)) - j_dt2
    state = np.minimum(np.minimum(approach, braking), np.minimum(bound, step + signed))
    dynamic = np.minimum(P[_ACCELERATION_LIMIT] * dt + signed, P[_JERK_LIMIT] * dt * dt + _SIGN * (v + a * dt))
    lower, upper = -state[1], state[0]
    high = dynamic[0]
    low = np.minimum(-dynamic[1], high)
    stop = np.where(upper < low, low, high)
    lower, upper = np.maximum(lower, low), np.minimum(upper, high)
    empty = lower > upper
    bounds[0] = np.where(empty, stop, lower)
    bounds[1] = np.where(empty, stop, upper)
    ceiling[: len(q)] = bounds[1]
    ceiling[len(q) :] = -bounds[0]


# Distances ----------------------------------------------------------------------------------------------------


def _closest(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""Ericson's closest points (Real-Time Collision Detection, 5.1.9) of segments :math:`p_1 + s d_1` and
    :math:`p_2 + t d_2`, :math:`s, t \in [0, 1]`, row by row: with :math:`r = p_1 - p_2`, :math:`a = d_1^2`,
    :math:`e = d_2^2`, :math:`b = d_1 \cdot d_2`, :math:`c = d_1 \cdot r`, :math:`f = d_2 \cdot r`, first
    :math:`s = \mathrm{clip}((b f - c e) / (a e - b^2))` (0 for parallel segments), :math:`t = (b s + f) / e`,
    and s again from the clipped t; a segment shorter than 1e-6 is its start point."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f, c, b = _dot(d1, d1), _dot(d2, d2), _dot(d2, r), _dot(d1, r), _dot(d1, d2)
    point1, point2 = a <= 1e-12, e <= 1e-12
    safe_a, safe_e = np.where(point1, 1.0, a), np.where(point2, 1.0, e)
    denom = a * e - b * b
    crossing = denom > 1e-12
    s = np.where(crossing, np.clip((b * f - c * e) / np.where(crossing, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / safe_e
    s = np.where(t < 0.0, np.clip(-c / safe_a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / safe_a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    s = np.where(point1, 0.0, np.where(point2, np.clip(-c / safe_a, 0.0, 1.0), s))
    t = np.where(point1, np.where(point2, 0.0, np.clip(f / safe_e, 0.0, 1.0)), np.where(point2, 0.0, t))
    return p1 + s[:, None] * d1, p2 + t[:, None] * d2


def closest_points(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray, out1: np.ndarray, out2: np.ndarray
) -> None:
    """The closest points of segments [p1, q1] and [p2, q2] (N x 3 each) into out1 and out2 (:func:`_closest`)."""
    out1[:], out2[:] = _closest(p1, q1, p2, q2)


def _bodies(index: np.ndarray, count: int, name: str) -> np.ndarray:
    """Body indices (a float column, truncated as the C's cast) checked against ``count`` bodies."""
    body = index.astype(int)
    if ((body < 0) | (body >= count)).any():
        raise ValueError(f"{name}: a body index outside {'frames' if name == 'capsules' else 'origins'}")
    return body


def capsule_pairs(
    frames: np.ndarray, capsules: np.ndarray, obstacles: np.ndarray, within: float, out: np.ndarray
) -> int:
    r"""The robot capsules' segments in the base frame (``frames``: each body's rotation row-major, then its
    position) against the obstacles': the pairs whose bounding spheres, then whose surfaces, are at most ``within``
    apart, in row-major (capsule, obstacle) order, into the first k rows of ``out`` (PAIR_COLUMNS: capsule, body,
    obstacle, the closest points on the capsule's segment and the obstacle's, the unit normal from the first to
    the second, +z where they meet, the surface distance); returns k."""
    body = _bodies(capsules[:, _CAPSULE_BODY], len(frames), "capsules")
    rotation, position = frames[body, :9].reshape(-1, 3, 3), frames[body, 9:]
    start = position + _dot(rotation, capsules[:, None, _CAPSULE_START:_CAPSULE_END])
    end = position + _dot(rotation, capsules[:, None, _CAPSULE_END:_CAPSULE_RADIUS])
    first, second = obstacles[:, _OBSTACLE_START:_OBSTACLE_END], obstacles[:, _OBSTACLE_END:_OBSTACLE_RADIUS]
    offset = (0.5 * (first + second))[None] - (0.5 * (start + end))[:, None]
    gap = np.sqrt(_dot(offset, offset)) - capsules[:, _CAPSULE_BOUND, None] - obstacles[None, :, _OBSTACLE_BOUND]
    capsule, obstacle = np.nonzero(gap <= within)
    point, other = _closest(start[capsule], end[capsule], first[obstacle], second[obstacle])
    direction = other - point
    norm = np.sqrt(_dot(direction, direction))
    distance = norm - capsules[capsule, _CAPSULE_RADIUS] - obstacles[obstacle, _OBSTACLE_RADIUS]
    apart = norm > 1e-9
    normal = np.where(apart[:, None], direction / np.where(apart, norm, 1.0)[:, None], _UP)
    columns = (capsule, body[capsule], obstacle, point, other, normal, distance)
    pairs = np.column_stack(columns)[distance <= within]
    out[: len(pairs)] = pairs
    return len(pairs)


def distance_rows(pairs: np.ndarray, jacobians: np.ndarray, origins: np.ndarray, rows: np.ndarray) -> None:
    r"""Each pair's distance rate row :math:`-(n^T J_v + (r \times n)^T J_\omega)` into ``rows`` (k x n): r from its
    body's origin (``origins``, B x 3) to its closest point, J its body's Jacobian :math:`[v; \omega]` (rows 6b to
    6b + 5 of ``jacobians``)."""
    body = _bodies(pairs[:, _PAIR_BODY], len(origins), "pairs")
    J = jacobians.reshape(len(origins), 6, -1)[body]
    normal = pairs[:, _PAIR_NORMAL : _PAIR_NORMAL + 3]
    arm = np.cross(pairs[:, _PAIR_POINT : _PAIR_POINT + 3] - origins[body], normal)
    rate = np.zeros(rows.shape)
    for i in range(3):
        rate += normal[:, i, None] * J[:, i] + arm[:, i, None] * J[:, 3 + i]
    rows[:] = -rate


def damper(
    rows: np.ndarray,
    distances: np.ndarray,
    q: np.ndarray,
    q0: np.ndarray,
    activation: float,
    margin: float,
    gain: float,
    out_rows: np.ndarray,
    out_bound: np.ndarray,
) -> int:
    r"""The first-order distance model :math:`d = d_0 + \mathrm{rows}\,(q - q_0)` of the tracked pairs; those with
    :math:`d \le` ``activation``, with the velocity damper's lower bound :math:`\min(-\gamma (d - m), 0)`, into the
    first k rows of ``out_rows`` and ``out_bound``; returns k."""
    distance = distances + rows @ (q - q0)
    near = distance <= activation
    k = int(near.sum())
    out_rows[:k] = rows[near]
    out_bound[:k] = np.minimum(-gain * (distance[near] - margin), 0.0)
    return k


# Pose tasks ---------------------------------------------------------------------------------------------------


def _cap(part: np.ndarray, limit: float) -> None:
    """Scale ``part`` in place to norm ``limit`` when it is longer."""
    norm = float(np.sqrt(part @ part))
    if norm > limit:
        part *= limit / norm


def pose_rows(
    position: np.ndarray,
    quat: np.ndarray,
    J: np.ndarray,
    reference: np.ndarray,
    selected: np.ndarray,
    settings: np.ndarray,
    out_J: np.ndarray,
    out_rate: np.ndarray,
    out_error: np.ndarray,
) -> int:
    r"""A pose task's rows (paper Eq. 6): the error :math:`[p_d - p;\ e_o]`, :math:`e_o` the vector part of
    :math:`q_d \otimes q^{-1}` on the short way round (q the frame's unit quaternion, by ``mju_mat2Quat``); its rows
    selected by the 6 flags ``selected``, and those of J (6 x n) and of the reference twist, on the desired tool
    axes (the rows of :math:`\mathrm{diag}(I, R_d^T)`) with ``in_target_frame``; the rate :math:`\dot x_d +`
    ``gain`` error with its linear and angular parts capped in norm. ``reference``: :math:`p_d` (3),
    :math:`q_d` (4), :math:`R_d` (9, row-major), :math:`\dot x_d` (6); ``settings``: gain, max_speed,
    max_angular_speed, in_target_frame. Into ``out_J`` (k x n), ``out_rate`` and ``out_error`` (k); returns k."""
    inverse, product = np.empty(4), np.empty(4)
    mujoco.mju_negQuat(inverse, quat)
    mujoco.mju_mulQuat(product, reference[_REFERENCE_QUAT:_REFERENCE_ROTATION], inverse)
    full = np.concatenate([reference[:_REFERENCE_QUAT] - position, product[1:] if product[0] >= 0.0 else -product[1:]])
    twist = reference[_REFERENCE_TWIST:REFERENCE_COLUMNS]
    rows = np.flatnonzero(selected)
    if settings[_SETTING_TARGET_FRAME]:
        axes = np.eye(6)
        axes[3:, 3:] = reference[_REFERENCE_ROTATION:_REFERENCE_TWIST].reshape(3, 3).T
        select = axes[rows]
        out_J[:], out_error[:], rate = select @ J, select @ full, select @ twist
    else:
        out_J[:], out_error[:], rate = J[rows], full[rows], twist[rows]
    out_rate[:] = rate + settings[_SETTING_GAIN] * out_error  # the reference's feed-forward plus feedback
    linear = int((rows < 3).sum())
    _cap(out_rate[:linear], settings[_SETTING_SPEED])
    _cap(out_rate[linear:], settings[_SETTING_ANGULAR_SPEED])
    return len(rows)


# Perception ---------------------------------------------------------------------------------------------------


def pad_contacts(
    geom: np.ndarray,
    pair_pad: np.ndarray,
    efc_address: np.ndarray,
    dim: np.ndarray,
    efc_force: np.ndarray,
    frame: np.ndarray,
    pos: np.ndarray,
    forces: np.ndarray | None,
    out: np.ndarray,
) -> None:
    r"""Each pad's contacts with the grasped body summed (perception.contacts.GraspContacts.measure): contact c, of
    geom pair ``geom[c]``, belongs to pad ``pair_pad[geom1, geom2]`` (-1: none); its force in its contact frame
    (normal, tangent 1, tangent 2) is ``forces[c]``, or with ``forces`` None (elliptic cones) its constraint rows
    ``efc_force[efc_address[c] + i]`` for i < ``dim[c]`` (zero beyond, or without rows), as ``mj_contactForce``
    reads them. Into ``out`` (pads x PAD_COLUMNS), in contact order: the normal force, the tangential force in the
    base frame (``frame``: rows normal, tangent 1, tangent 2) and the normal-force-weighted sum of the contact
    positions ``pos``."""
    out[:] = 0.0
    first, second = geom[:, 0], geom[:, 1]
    known = (first >= 0) & (second >= 0) & (first < len(pair_pad)) & (second < len(pair_pad))
    pad = np.full(len(geom), -1)
    pad[known] = pair_pad[first[known], second[known]]
    mine = (pad >= 0) & (pad < len(out))
    if forces is None:
        index = efc_address[:, None] + np.arange(3)
        read = (efc_address[:, None] >= 0) & (np.arange(3) < dim[:, None]) & (index < len(efc_force))
        forces = np.zeros((len(geom), 3))
        forces[read] = efc_force[index[read]]
    tangential = forces[:, 1:2] * frame[:, 3:6] + forces[:, 2:3] * frame[:, 6:9]
    sums = np.column_stack([forces[:, 0], tangential, forces[:, :1] * pos])
    np.add.at(out, pad[mine], sums[mine])  # unbuffered: the contacts added in order, as the C adds them


def depth_cloud(
    depth: np.ndarray, camera: np.ndarray, box: np.ndarray, focus: np.ndarray | None, out: np.ndarray
) -> int:
    r"""The detection's point cloud: every pixel (u, v) of the depth image (H x W float32 [m]) with
    :math:`0 < d <` max_depth (compared in float32) deprojected at its centre (paper Eq. 40: :math:`x = (u + 0.5
    - c_x) d / f_x`, :math:`y = (v + 0.5 - c_y) d / f_y`, :math:`z = d`), moved to the base frame (Eq. 41,
    :math:`P = R P_c + l`) and kept inside ``box`` [lower, upper] and, with ``focus`` (centre, radius), the ball;
    in row-major pixel order into the first k rows of ``out``; returns k."""
    v, u = np.nonzero((depth > 0.0) & (depth < np.float32(camera[_CAMERA_MAX_DEPTH])))
    d = depth[v, u].astype(float)
    x = (u + 0.5 - camera[_CAMERA_CX]) * d / camera[_CAMERA_FX]
    y = (v + 0.5 - camera[_CAMERA_CY]) * d / camera[_CAMERA_FY]
    R = camera[_CAMERA_ROTATION:_CAMERA_TRANSLATION].reshape(3, 3)
    points = x[:, None] * R[:, 0] + y[:, None] * R[:, 1] + d[:, None] * R[:, 2] + camera[_CAMERA_TRANSLATION:]
    inside = ((points >= box[:3]) & (points <= box[3:])).all(axis=1)
    if focus is not None:
        offset = points - focus[:3]
        inside &= _dot(offset, offset) <= focus[3] * focus[3]
    kept = points[inside]
    out[: len(kept)] = kept
    return len(kept)


_ACTIVATIONS: dict[int, Callable[[np.ndarray], np.ndarray]] = {
    ACTIVATION_IDENTITY: lambda a: a,
    ACTIVATION_RELU: lambda a: np.maximum(a, 0.0),
    ACTIVATION_TANH: np.tanh,
    ACTIVATION_LOGISTIC: lambda a: 1.0 / (1.0 + np.exp(-a)),
}


def tactile(
    depths: np.ndarray,
    xmat: np.ndarray,
    pinv_t: np.ndarray,
    q: np.ndarray,
    radius: np.ndarray,
    side: np.ndarray,
    rest: np.ndarray,
    transform_t: np.ndarray,
    w1: np.ndarray,
    b1: np.ndarray,
    w2: np.ndarray,
    b2: np.ndarray,
    v0: float,
    activation: int,
    out: np.ndarray,
) -> None:
    r"""Every pad's tactile estimate (perception.tactile.TactilePerception.estimate documents the model) from its
    marker taxels' depths (P x n) into ``out`` (P x TACTILE_COLUMNS): the marker sphere's centre by the
    pseudo-inverse, :math:`(c_y, c_z, w) = ((R - d_k)^2 - y_k^2 - z_k^2) P^{+T}`, :math:`c_x = v_0 - \sigma
    \sqrt{\max(w - c_y^2 - c_z^2, 0)}`; the deflection :math:`D = T (c - c_{rest})`, zero when no taxel is
    touched; :math:`f^s = F(|D_x|, |D_y|, D_z) - F(0)` for the MLP :math:`F(x) = \phi(x W_1 + b_1) W_2 + b_2`, its
    shear signed as D and its normal clipped at 0; :math:`f^b = R_{geom} (f^s_z, f^s_x, f^s_y)` from the pad
    surface geom's orientation ``xmat`` (P x 9), and f^b less its normal part :math:`f^s_z` along the geom's x."""
    if activation not in _ACTIVATIONS:
        raise ValueError(f"tactile: activation {activation}, not an ACTIVATION_* code")
    phi = _ACTIVATIONS[activation]

    def force_map(features: np.ndarray) -> np.ndarray:
        return phi(features @ w1 + b1) @ w2 + b2

    r = radius[:, None] - depths
    solution = (r * r - q) @ pinv_t  # (P, 3): c_y, c_z, w
    w = solution[:, 2] - solution[:, 0] * solution[:, 0] - solution[:, 1] * solution[:, 1]
    delta = np.column_stack([v0 - side * np.sqrt(np.maximum(w, 0.0)) - rest[:, 0], solution[:, :2] - rest[:, 1:]])
    touching = depths.max(axis=1) > 0.0
    D = np.einsum("pj,pji->pi", delta, transform_t.reshape(-1, 3, 3)) * touching[:, None]
    fs = force_map(np.column_stack([np.abs(D[:, :2]), D[:, 2]])) - force_map(np.zeros(3))
    fs[:, :2] = np.copysign(fs[:, :2], D[:, :2])
    fs[:, 2] = np.maximum(fs[:, 2], 0.0)
    rotation = xmat.reshape(-1, 3, 3)
    fb = np.einsum("pij,pj->pi", rotation, fs[:, [2, 0, 1]])  # f^s on the geom's axes: x_s = y, y_s = z, z_s = x
    out[:] = np.hstack([D, fs, fb, fb - rotation[:, :, 0] * fs[:, 2:3]])
