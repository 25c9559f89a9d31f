"""The control tick's dense QPs, compiled (``_qp.c``; its header comment documents each function)."""

import numpy as np

SOLVED: int
INFEASIBLE: int
NOT_CONVEX: int
MAX_N: int
SOURCE_SHA256: str
BOX_ROWS: int

def solve(
    A: np.ndarray | None, b: np.ndarray | None, rho: float, G: np.ndarray | None, h: np.ndarray | None, x: np.ndarray
) -> int: ...
def null_within(J: np.ndarray, Z: np.ndarray | None, tolerance: float, out: np.ndarray) -> int: ...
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
) -> int: ...
def joint_box(
    q: np.ndarray, v: np.ndarray, a: np.ndarray, dt: float, P: np.ndarray, bounds: np.ndarray, ceiling: np.ndarray
) -> None: ...
