r"""Building and solving the stack's quadratic programs with PlaCo's ``Problem`` (eiquadprog).

Building (:func:`build_weighted`, :func:`build_level`) is kept apart from solving (:func:`solve`).

* **weighted** (paper Eq. 4-5): one QP over :math:`\dot q`; hard tasks are equality constraints, soft tasks add
  :math:`\alpha^2\|J\dot q - \Omega e\|^2` to the cost (rows scaled by :math:`\alpha`, Eq. 5).
* **lexicographic** (paper Eq. 9): one QP per level. Level k is solved inside the solution set of the levels above
  by the parametrisation :math:`\dot q = \dot q_{k-1} + Z_{k-1} z`, where :math:`Z_{k-1}` is an orthonormal basis of
  the null space of the stacked Jacobians above; the task residual is the slack. Every inequality constraint is
  hard at every level, so the higher levels' optimal task rates are preserved exactly.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np
import placo

from isot_cli.control.constraints import InequalityRows
from isot_cli.errors import InfeasibleError


#: Round-off allowed on inequalities re-expressed in a lower level's null-space coordinates [rad/s, m/s]
#: (eiquadprog returns solutions that sit up to ~1e-9 outside active constraints).
FEASIBILITY_TOLERANCE = 1e-6


class Equality(NamedTuple):
    name: str
    matrix: np.ndarray  #: J (m x n)
    target: np.ndarray  #: Omega e (m,)
    weight: float  #: alpha; ignored for hard equalities


class Inequality(NamedTuple):
    name: str
    rows: InequalityRows


class BuiltQP(NamedTuple):
    problem: placo.Problem
    variable: placo.Variable
    names: tuple[str, ...]  #: hard items (for infeasibility diagnosis)


class Workspace:
    """Allocation kept across ticks: PlaCo problems (one per variable count) and the buffers the task rows are
    stacked into, so that a tick only re-fills numbers."""

    def __init__(self) -> None:
        self._problems: dict[int, tuple[placo.Problem, placo.Variable]] = {}
        self._buffers: dict[tuple[str, int, int], tuple[np.ndarray, np.ndarray]] = {}

    def problem(self, size: int) -> tuple[placo.Problem, placo.Variable]:
        entry = self._problems.get(size)
        if entry is None:
            problem = placo.Problem()
            entry = self._problems[size] = (problem, problem.add_variable(size))
        else:
            entry[0].clear_constraints()
        return entry

    def buffers(self, key: str, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
        entry = self._buffers.get((key, rows, cols))
        if entry is None:
            entry = self._buffers[(key, rows, cols)] = (np.empty((rows, cols)), np.empty(rows))
        return entry


def _expression(matrix: np.ndarray, offset: np.ndarray) -> placo.Expression:
    expression = placo.Expression()
    expression.A = matrix
    expression.b = offset
    return expression


def _stack(workspace: Workspace, key: str, items: Sequence[Equality], weighted: bool
           ) -> tuple[np.ndarray, np.ndarray]:
    r"""Stack equality rows into one block :math:`J x = v`. With ``weighted``, task i's rows are scaled by its
    :math:`\alpha_i`, as in the augmented Jacobian of Eq. 5: :math:`\|J x - v\|^2 = \sum_i \alpha_i^2\|J_i x - v_i\|^2`."""
    rows = sum(len(item.target) for item in items)
    J, v = workspace.buffers(key, rows, items[0].matrix.shape[1])
    r = 0
    for item in items:
        k = len(item.target)
        if weighted:
            np.multiply(item.matrix, item.weight, out=J[r:r + k])
            np.multiply(item.target, item.weight, out=v[r:r + k])
        else:
            J[r:r + k] = item.matrix
            v[r:r + k] = item.target
        r += k
    return J, v


def _add_inequalities(problem: placo.Problem, inequalities: Sequence[Inequality], basis: np.ndarray | None,
                      base: np.ndarray | None, tolerance: float = 0.0) -> None:
    r"""All inequalities as one block :math:`[A; -A]\,x \le [u; -l]` (infinite bounds dropped).

    With a ``basis`` (a lower lexicographic level), rows are re-expressed in z; rows the levels above already
    decided (:math:`A Z = 0`) are dropped, and the others are relaxed by ``tolerance``, so that z = 0 (the levels
    above's solution, which eiquadprog returns up to ~1e-9 outside its active constraints) stays feasible.
    """
    blocks, bounds = [], []
    for item in inequalities:
        A, lower, upper = item.rows.matrix, item.rows.lower, item.rows.upper
        if basis is not None:
            offset = A @ base
            A = A @ basis
            active = np.abs(A).max(axis=1) > FEASIBILITY_TOLERANCE if A.shape[1] else np.zeros(len(A), bool)
            A, lower, upper = A[active], (lower - offset)[active] - tolerance, (upper - offset)[active] + tolerance
        elif item.rows.box:  # finite by construction
            blocks += [A, -A]
            bounds += [upper, -lower]
            continue
        finite_upper, finite_lower = np.isfinite(upper), np.isfinite(lower)
        blocks += [A[finite_upper], -A[finite_lower]]
        bounds += [upper[finite_upper], -lower[finite_lower]]
    if blocks:
        problem.add_constraint(_expression(np.vstack(blocks), -np.concatenate(bounds)) <= 0)


def build_weighted(n: int, hard: Sequence[Equality], soft: Sequence[Equality], inequalities: Sequence[Inequality],
                   regularization: float, workspace: Workspace | None = None) -> BuiltQP:
    """One QP: ``hard`` as equalities, ``soft`` as weighted least squares, ``inequalities`` as constraints."""
    workspace = workspace or Workspace()
    problem, variable = workspace.problem(n)
    if hard:
        J, v = _stack(workspace, "hard", hard, weighted=False)
        problem.add_constraint(_expression(J, -v) == 0).configure("hard", 1.0)
    if soft:
        J, v = _stack(workspace, "soft", soft, weighted=True)
        problem.add_constraint(_expression(J, -v) == 0).configure("soft", 1.0)
    _add_inequalities(problem, inequalities, None, None)
    problem.regularization = regularization
    return BuiltQP(problem, variable, tuple(i.name for i in hard) + tuple(i.name for i in inequalities))


def build_level(base: np.ndarray, basis: np.ndarray, level: Sequence[Equality], inequalities: Sequence[Inequality],
                regularization: float, workspace: Workspace | None = None, depth: int = 0) -> BuiltQP:
    r"""QP of the ``depth``-th lexicographic level in the reduced variable z: :math:`\dot q = \dot q_{base} + Z z`.
    The first level (depth 0) is solved in qdot itself, with the exact bounds."""
    workspace = workspace or Workspace()
    problem, variable = workspace.problem(basis.shape[1])
    J, v = _stack(workspace, "level", level, weighted=True)
    problem.add_constraint(_expression(J @ basis, J @ base - v) == 0).configure("soft", 1.0)
    if depth == 0:
        _add_inequalities(problem, inequalities, None, None)
    else:
        _add_inequalities(problem, inequalities, basis, base, depth * FEASIBILITY_TOLERANCE)
    problem.regularization = regularization
    return BuiltQP(problem, variable, tuple(i.name for i in inequalities))


def solve(qp: BuiltQP) -> np.ndarray:
    """Solve a built QP; raises :class:`InfeasibleError` when eiquadprog finds no solution."""
    try:
        qp.problem.solve()
    except RuntimeError as exc:  # placo.QPError derives from RuntimeError
        raise InfeasibleError(f"QP infeasible: {exc}") from None
    solution = np.array(qp.variable.value)
    if not np.all(np.isfinite(solution)):
        raise InfeasibleError("QP returned a non-finite solution")
    return solution


def merge_boxes(inequalities: Sequence[Inequality]) -> list[Inequality]:
    """Intersect every bound on qdot itself (identity rows) into one box; other constraints pass through."""
    boxes = [item for item in inequalities if item.rows.box]
    if len(boxes) < 2:
        return list(inequalities)
    lower, upper = boxes[0].rows.lower, boxes[0].rows.upper
    for item in boxes[1:]:
        lower, upper = np.maximum(lower, item.rows.lower), np.minimum(upper, item.rows.upper)
    merged = Inequality("+".join(b.name for b in boxes),
                        InequalityRows(boxes[0].rows.matrix, np.minimum(lower, upper), upper, box=True))
    return [merged] + [item for item in inequalities if not item.rows.box]


def null_space(matrix: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
    """Orthonormal basis (columns) of the null space of ``matrix``."""
    if matrix.shape[0] == 0:
        return np.eye(matrix.shape[1])
    _, singular, vt = np.linalg.svd(matrix)
    rank = int(np.sum(singular > tolerance * max(1.0, singular[0] if singular.size else 0.0)))
    return vt[rank:].T


def solve_lexicographic(n: int, levels: Sequence[Sequence[Equality]], inequalities: Sequence[Inequality],
                        regularization: float, workspace: Workspace | None = None) -> tuple[np.ndarray, list[int]]:
    """Cascade of Eq. 9. Returns qdot and, per level, the number of free directions it was solved in."""
    qdot = np.zeros(n)
    basis = np.eye(n)
    freedom = []
    for depth, level in enumerate(levels):
        freedom.append(basis.shape[1])
        if basis.shape[1] == 0:
            continue
        z = solve(build_level(qdot, basis, level, inequalities, regularization, workspace, depth))
        qdot = qdot + basis @ z
        stacked = np.vstack([item.matrix for item in level]) @ basis
        basis = basis @ null_space(stacked)
    return qdot, freedom


def diagnose(n: int, hard: Sequence[Equality], inequalities: Sequence[Inequality], regularization: float
             ) -> str | None:
    """Name the hard task or constraint whose removal makes the hard part of a QP feasible, if any one does."""
    def feasible(hard_items, inequality_items) -> bool:
        try:
            solve(build_weighted(n, hard_items, [], inequality_items, regularization))
            return True
        except InfeasibleError:
            return False

    for i, item in enumerate(hard):
        if feasible([h for j, h in enumerate(hard) if j != i], inequalities):
            return f"hard task {item.name!r}"
    for i, item in enumerate(inequalities):
        if feasible(hard, [c for j, c in enumerate(inequalities) if j != i]):
            return f"constraint {item.name!r}"
    return None
