r"""Building and solving the stack's quadratic programs with PlaCo's ``Problem`` (eiquadprog).

Building (:func:`build_weighted`, :func:`build_level`) is kept apart from solving (:func:`solve`).

* **weighted** (paper Eq. 4-5): one QP over :math:`\dot q`; hard tasks are equality constraints, soft tasks add
  :math:`\alpha\|J\dot q - \Omega e\|^2` to the cost.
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


def _expression(matrix: np.ndarray, offset: np.ndarray) -> placo.Expression:
    expression = placo.Expression()
    expression.A = matrix
    expression.b = offset
    return expression


def _add_inequality(problem: placo.Problem, matrix: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    finite_upper, finite_lower = np.isfinite(upper), np.isfinite(lower)
    if finite_upper.any():
        problem.add_constraint(_expression(matrix[finite_upper], -upper[finite_upper]) <= 0)
    if finite_lower.any():
        problem.add_constraint(_expression(matrix[finite_lower], -lower[finite_lower]) >= 0)


def build_weighted(n: int, hard: Sequence[Equality], soft: Sequence[Equality], inequalities: Sequence[Inequality],
                   regularization: float) -> BuiltQP:
    """One QP: ``hard`` as equalities, ``soft`` as weighted least squares, ``inequalities`` as constraints."""
    problem = placo.Problem()
    variable = problem.add_variable(n)
    for item in hard:
        problem.add_constraint(_expression(item.matrix, -item.target) == 0).configure("hard", 1.0)
    for item in soft:
        problem.add_constraint(_expression(item.matrix, -item.target) == 0).configure("soft", item.weight)
    for item in inequalities:
        _add_inequality(problem, item.rows.matrix, item.rows.lower, item.rows.upper)
    problem.regularization = regularization
    return BuiltQP(problem, variable, tuple(i.name for i in hard) + tuple(i.name for i in inequalities))


def build_level(base: np.ndarray, basis: np.ndarray, level: Sequence[Equality], inequalities: Sequence[Inequality],
                regularization: float) -> BuiltQP:
    r"""QP of one lexicographic level in the reduced variable z: :math:`\dot q = \dot q_{base} + Z z`."""
    problem = placo.Problem()
    variable = problem.add_variable(basis.shape[1])
    for item in level:
        problem.add_constraint(_expression(item.matrix @ basis, item.matrix @ base - item.target) == 0).configure(
            "soft", item.weight)
    for item in inequalities:
        offset = item.rows.matrix @ base
        _add_inequality(problem, item.rows.matrix @ basis, item.rows.lower - offset, item.rows.upper - offset)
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
    lower = np.max([b.rows.lower for b in boxes], axis=0)
    upper = np.min([b.rows.upper for b in boxes], axis=0)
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
                        regularization: float) -> tuple[np.ndarray, list[int]]:
    """Cascade of Eq. 9. Returns qdot and, per level, the number of free directions it was solved in."""
    qdot = np.zeros(n)
    basis = np.eye(n)
    freedom = []
    for level in levels:
        freedom.append(basis.shape[1])
        if basis.shape[1] == 0:
            continue
        z = solve(build_level(qdot, basis, level, inequalities, regularization))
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
