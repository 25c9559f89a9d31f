"""isot's compiled kernels (``_kernels.c``; its header comment documents each function). ``_kernels_numpy`` has the
same API in numpy (its SOURCE_SHA256 is None); ``isot_cli.kernels`` chooses which one isot runs."""

import numpy as np

SOLVED: int
INFEASIBLE: int
NOT_CONVEX: int
MAX_N: int
SOURCE_SHA256: str
BOX_ROWS: int
CAPSULE_COLUMNS: int
OBSTACLE_COLUMNS: int
PAIR_COLUMNS: int
TACTILE_COLUMNS: int
REFERENCE_COLUMNS: int
SETTINGS: int
PAD_COLUMNS: int
CAMERA_COLUMNS: int
ACTIVATION_IDENTITY: int
ACTIVATION_RELU: int
ACTIVATION_TANH: int
ACTIVATION_LOGISTIC: int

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
def closest_points(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray, out1: np.ndarray, out2: np.ndarray
) -> None: ...
def capsule_pairs(
    frames: np.ndarray, capsules: np.ndarray, obstacles: np.ndarray, within: float, out: np.ndarray
) -> int: ...
def distance_rows(pairs: np.ndarray, jacobians: np.ndarray, origins: np.ndarray, rows: np.ndarray) -> None: ...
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
) -> int: ...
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
) -> None: ...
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
) -> int: ...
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
) -> None: ...
def depth_cloud(
    depth: np.ndarray, camera: np.ndarray, box: np.ndarray, focus: np.ndarray | None, out: np.ndarray
) -> int: ...
