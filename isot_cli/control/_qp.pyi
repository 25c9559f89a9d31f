"""The control tick's dense QP, compiled (``_qp.c``)."""

import numpy as np

SOLVED: int
INFEASIBLE: int
NOT_CONVEX: int
MAX_N: int

def solve(
    A: np.ndarray | None, b: np.ndarray | None, rho: float, G: np.ndarray | None, h: np.ndarray | None, x: np.ndarray
) -> int: ...
def null_space(M: np.ndarray, tolerance: float, out: np.ndarray) -> int: ...
