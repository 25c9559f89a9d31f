"""Tactile force estimation from MuJoCo ``tactile`` sensors (paper Section III-D, Eq. 12).

Each finger pad carries a 4x4-taxel tactile sensor. Its output (48 values) is three blocks of 16: the penetration
depth ``d`` [m] and two unsigned tangential slip speeds ``|v_1|, |v_2|`` [m/s] per taxel. This module turns one pad's
reading into

* the 3D deformation ``D = (D_x, D_y, D_z)`` [m] (:class:`TactileFeatures`): bicubic-spline interpolation of the
  taxel fields to a dense surface, ``D_z`` the peak interpolated depth, ``D_x, D_y`` the lateral deformation of a
  viscoelastic skin driven by the interpolated slip speeds (steady state ``D = tau |v|``, peak); the Laplacian
  post-processing of MuJoCo's documentation (Poisson equation with zero Dirichlet boundary) gives the lateral
  displacement field of the elastomer as a diagnostic;
* the contact force in the pad's sensor frame ``f^s = Neural(D_x, D_y, D_z)`` (:class:`TactileForceMap`, an MLP
  with 5 hidden neurons evaluated with numpy);
* the force in the robot base frame ``f^b = R_s^b f^s`` (Eq. 12) and the friction-cone ratio
  (:func:`slip_ratio`).

All interpolation and Poisson operators are linear in the taxel values, so they are precomputed once as matrices and
an estimate is a handful of small matrix products. See ``docs/tactile.md`` for the math and the frames.

**Sensor frame ``s``** (per pad, right-handed): ``z_s`` the plate normal pointing from the pad towards the grasped
object (the finger's closing direction), ``y_s`` along the finger (the compiled plate geom's z axis), ``x_s =
y_s x z_s`` across the finger. ``f^s`` is the force the pad exerts on the object: ``f_z >= 0`` the squeeze. MuJoCo's
slip speeds are unsigned, so the direction of shear along ``x_s``/``y_s`` is unobservable: the tangential components
of ``f^s`` are magnitudes ``|f_x|, |f_y| >= 0`` (enough for the friction cone, not for the sign of the shear).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import mujoco
import numpy as np
from scipy.interpolate import RectBivariateSpline

from isot_cli import constants as C
from isot_cli.errors import IsotError
from isot_cli.perception import models as trained

#: Points per axis of the dense interpolated surface (over the taxel hull).
DENSE = 15
#: Relaxation time of the viscoelastic skin model dD/dt = |v| - D/tau [s]; the steady state is D = tau |v|.
SKIN_TAU = 0.05
#: Gain of the Laplacian lateral displacement (alpha of MuJoCo's docs, grid units).
LAPLACIAN_ALPHA = 1.0
#: Friction coefficient of the paper's grasp stability criterion.
MU = 0.75
#: Normal force below which a pad counts as not in contact [N] (its slip ratio is then infinite).
MIN_NORMAL = 0.5
#: Mean depth below which a pad counts as not in contact [m] (paper form).
MIN_DEPTH = 1e-6
FORMS = ("coulomb", "paper")


class TactileModelMissing(IsotError):
    """The tactile dataset is not where :func:`load_tactile_model` looks for it."""


class TaxelGrid(NamedTuple):
    """Where the taxels are: sensor-frame coordinates of the grid lines and, per taxel, its (row, column)."""

    x: np.ndarray  #: (nx,) increasing x_s coordinates [m]
    y: np.ndarray  #: (ny,) increasing y_s coordinates [m]
    index: np.ndarray  #: (16, 2) grid indices (ix, iy) of sensordata taxel k


def taxel_grid(model: mujoco.MjModel, mesh: str = C.TACTILE_MESH) -> TaxelGrid:
    """The taxel grid of the compiled plate mesh: the compiled mesh frame has the plate normal along x (geom x), the
    sensor frame has x_s = geom y, y_s = geom z."""
    mid = model.mesh(mesh).id
    adr, n = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
    vert = np.asarray(model.mesh_vert[adr:adr + n], dtype=float)
    xs, ys = vert[:, 1], vert[:, 2]
    gx, gy = np.unique(np.round(xs, 9)), np.unique(np.round(ys, 9))
    if len(gx) * len(gy) != n:
        raise IsotError(f"tactile mesh {mesh!r}: {n} vertices do not form a rectangular grid")
    index = np.stack([np.searchsorted(gx, np.round(xs, 9)), np.searchsorted(gy, np.round(ys, 9))], axis=1)
    return TaxelGrid(gx, gy, index)


def _grid_values(grid: TaxelGrid, taxels: np.ndarray) -> np.ndarray:
    z = np.zeros((len(grid.x), len(grid.y)))
    z[grid.index[:, 0], grid.index[:, 1]] = taxels
    return z


def spline_surface(grid: TaxelGrid, taxels: np.ndarray, dense: int = DENSE) -> np.ndarray:
    """Direct scipy computation: the bicubic interpolating spline of one taxel field on the dense grid
    (dense, dense), indexed [x_s, y_s]."""
    kx, ky = min(3, len(grid.x) - 1), min(3, len(grid.y) - 1)
    spline = RectBivariateSpline(grid.x, grid.y, _grid_values(grid, taxels), kx=kx, ky=ky, s=0)
    u = np.linspace(grid.x[0], grid.x[-1], dense)
    v = np.linspace(grid.y[0], grid.y[-1], dense)
    return spline(u, v)


def laplacian_displacement(surface: np.ndarray, alpha: float = LAPLACIAN_ALPHA) -> tuple[np.ndarray, np.ndarray]:
    """Direct computation of MuJoCo's Laplacian post-processing on a dense depth surface (nx, ny): solve
    -lap(phi) = d (5-point stencil, zero Dirichlet boundary) by banded Cholesky, then central differences
    (dx, dy) = alpha/2 (phi[i+1] - phi[i-1]) with phi = 0 outside. Returns the (nx, ny) fields dx, dy."""
    from scipy.linalg import cho_solve_banded, cholesky_banded

    nx, ny = surface.shape
    # flatten with x fastest (k = iy*nx + ix), as in the docs' code; upper banded form, bandwidth nx
    n = nx * ny
    band = np.zeros((nx + 1, n))
    band[nx] = 4.0
    k = np.arange(n)
    band[nx - 1, 1:] = np.where(k[1:] % nx != 0, -1.0, 0.0)  # (k-1, k) neighbours in the same row
    band[0, nx:] = -1.0  # (k-nx, k)
    phi = cho_solve_banded((cholesky_banded(band), False), surface.T.reshape(-1)).reshape(ny, nx).T
    pad = np.pad(phi, 1)
    dx = 0.5 * alpha * (pad[2:, 1:-1] - pad[:-2, 1:-1])
    dy = 0.5 * alpha * (pad[1:-1, 2:] - pad[1:-1, :-2])
    return dx, dy


class TactileFeatures:
    """The linear operators of one pad's taxel grid, precomputed from scipy's spline applied to unit vectors.

    ``deformation(reading)`` maps a 48-value sensor reading to D = (D_x, D_y, D_z) [m]:
    D_z = peak of the dense depth surface, D_x = tau * peak of the dense |v_2| surface, D_y = tau * peak of the
    dense |v_1| surface (the peak, not the mean: the mean scales with the contact area, i.e. with the object's
    shape, the peak with the pad's compression, i.e. with the force). ``surface`` (dense x dense, 16) interpolates a taxel field; ``lateral_x``/``lateral_y``
    (dense^2, 16) give the Laplacian displacement field of the depth.
    """

    def __init__(self, grid: TaxelGrid, dense: int = DENSE, tau: float = SKIN_TAU, alpha: float = LAPLACIAN_ALPHA):
        self.grid, self.dense, self.tau, self.alpha = grid, dense, tau, alpha
        n = len(grid.index)
        eye = np.eye(n)
        cols = [spline_surface(grid, eye[k], dense) for k in range(n)]
        self.surface = np.stack([c.reshape(-1) for c in cols], axis=1)  # (dense^2, n)
        lat = [laplacian_displacement(c, alpha) for c in cols]
        self.lateral_x = np.stack([dx.reshape(-1) for dx, _ in lat], axis=1)
        self.lateral_y = np.stack([dy.reshape(-1) for _, dy in lat], axis=1)
        self.lateral_mean = np.stack([self.lateral_x.mean(axis=0), self.lateral_y.mean(axis=0)])  # (2, n)
        self._st = self.surface.T.copy()  # (n, dense^2)
        self.n = n
        #: sensordata blocks [depth, |v_1|, |v_2|] -> D = (D_x, D_y, D_z): v_1 is along y_s (the finger), v_2 along x_s
        self.order = np.array([2, 1, 0])
        self.gain = np.array([tau, tau, 1.0])

    def peaks(self, reading: np.ndarray) -> np.ndarray:
        """Peaks of the three interpolated fields (depth, |v_1|, |v_2|) of readings (..., 48) -> (..., 3)."""
        r = np.asarray(reading, dtype=float)
        fields = r.reshape(*r.shape[:-1], 3, self.n) @ self._st  # (..., 3, dense^2)
        return fields.max(axis=-1)

    def deformation(self, reading: np.ndarray) -> np.ndarray:
        """D = (D_x, D_y, D_z) [m] of one reading (48,), or of a batch (..., 48): the peaks of the dense surfaces,
        D_z = max d, D_x = tau max |v_2|, D_y = tau max |v_1|."""
        return self.peaks(reading)[..., self.order] * self.gain

    def depth_surface(self, reading: np.ndarray) -> np.ndarray:
        n = len(self.grid.index)
        return (self.surface @ np.asarray(reading)[:n]).reshape(self.dense, self.dense)

    def laplacian_field(self, reading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The elastomer's lateral displacement field (dx, dy), each (dense, dense), from the depth taxels."""
        d = np.asarray(reading)[:len(self.grid.index)]
        return ((self.lateral_x @ d).reshape(self.dense, self.dense),
                (self.lateral_y @ d).reshape(self.dense, self.dense))


class TactileForceMap:
    """f^s = Neural(D): standardize D, one hidden layer of 5 neurons, un-standardize f^s. Evaluated with numpy from
    a fitted ``MLPRegressor`` (``coefs_``, ``intercepts_``, its activation) and the input/output scalings."""

    def __init__(self, mlp, x_mean, x_scale, y_mean, y_scale):
        self.mlp = mlp
        self.w1, self.w2 = (np.asarray(c, dtype=float) for c in mlp.coefs_)
        self.b1, self.b2 = (np.asarray(b, dtype=float) for b in mlp.intercepts_)
        self.activation = mlp.activation
        self.x_mean, self.x_scale = np.asarray(x_mean, float), np.asarray(x_scale, float)
        self.y_mean, self.y_scale = np.asarray(y_mean, float), np.asarray(y_scale, float)
        # fold the standardizations into the layers: h = act(D @ W1' + b1'), f = h @ W2' + b2'
        self._w1 = self.w1 / self.x_scale[:, None]
        self._b1 = self.b1 - (self.x_mean / self.x_scale) @ self.w1
        self._w2 = self.w2 * self.y_scale[None, :]
        self._b2 = self.b2 * self.y_scale + self.y_mean

    def __call__(self, deformation: np.ndarray) -> np.ndarray:
        """f^s [N] of D (3,) or a batch (k, 3)."""
        h = deformation @ self._w1 + self._b1
        if self.activation == "relu":
            h = np.maximum(h, 0.0)
        elif self.activation == "tanh":
            h = np.tanh(h)
        elif self.activation == "logistic":
            h = 1.0 / (1.0 + np.exp(-h))
        return h @ self._w2 + self._b2

    def predict_sklearn(self, deformation: np.ndarray) -> np.ndarray:
        """The same map through scikit-learn (reference for the numpy evaluation)."""
        x = (np.atleast_2d(deformation) - self.x_mean) / self.x_scale
        return self.mlp.predict(x).reshape(-1, len(self.y_mean)) * self.y_scale + self.y_mean


def fit_force_map(deformation: np.ndarray, force: np.ndarray, seed: int = 0) -> TactileForceMap:
    """Fit the 5-neuron MLP (deterministic: ``random_state=seed``, L-BFGS) on standardized D and f^s."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPRegressor

    x_mean, x_scale = deformation.mean(axis=0), deformation.std(axis=0)
    y_mean, y_scale = force.mean(axis=0), force.std(axis=0)
    x_scale = np.where(x_scale > 0, x_scale, 1.0)
    y_scale = np.where(y_scale > 0, y_scale, 1.0)
    mlp = MLPRegressor(hidden_layer_sizes=(5,), activation="tanh", solver="lbfgs", alpha=1e-4, max_iter=5000,
                       tol=1e-7, random_state=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        mlp.fit((deformation - x_mean) / x_scale, (force - y_mean) / y_scale)
    return TactileForceMap(mlp, x_mean, x_scale, y_mean, y_scale)


def load_dataset(path=None) -> dict:
    path = trained.DEFAULT_DIR / trained.TACTILE_DATASET if path is None else path
    try:
        with np.load(path) as f:
            return {k: f[k] for k in f.files}
    except FileNotFoundError:
        raise TactileModelMissing(f"tactile dataset {path} not found; run `isot train tactile` to build it") from None


@functools.lru_cache(maxsize=4)
def load_tactile_model(path=None) -> TactileForceMap:
    """The force map fitted on the training part of the shipped dataset (deterministic, cached per process)."""
    data = load_dataset(path)
    n = int(data["train"])
    return fit_force_map(data["deformation"][:n], data["force"][:n], seed=int(data["seed"]))


class TactileEstimate(NamedTuple):
    """One pad's estimate."""

    deformation: np.ndarray  #: D = (D_x, D_y, D_z) [m]
    force_sensor: np.ndarray  #: f^s = (|f_x|, |f_y|, f_z), sensor frame [N]
    force_base: np.ndarray  #: f^b = R_s^b f^s, base (world) frame [N] (tangential sign unobservable)
    normal: float  #: f_z [N]
    tangential: np.ndarray  #: tangential part of f^b, base frame (3,) [N]


#: Sensor frame axes as columns in the compiled plate geom frame: x_s = geom y, y_s = geom z, z_s = geom x.
SENSOR_IN_GEOM = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


class TactilePerception:
    """Both pads' estimates from the tactile sensors only (sensordata and the surface geoms' poses)."""

    def __init__(self, model: mujoco.MjModel, sensor_names=C.TACTILE_SENSORS, surface_geoms=C.TACTILE_SURFACES,
                 force_map: TactileForceMap | None = None, mesh: str = C.TACTILE_MESH):
        self.model = model
        self.features = TactileFeatures(taxel_grid(model, mesh))
        self.force_map = load_tactile_model() if force_map is None else force_map
        idx = []
        for name in sensor_names:
            sid = model.sensor(name).id
            adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
            if dim != 3 * self.features.n:
                raise IsotError(f"tactile sensor {name!r} has {dim} values, expected {3 * self.features.n}")
            idx.append(np.arange(adr, adr + dim))
        self._idx = np.stack(idx)  # (pads, 48)
        self._geoms = np.array([model.geom(g).id for g in surface_geoms])

    def sensor_rotations(self, data: mujoco.MjData) -> np.ndarray:
        """R_s^b per pad (pads, 3, 3): the surface geom's orientation times the fixed sensor-in-geom axes."""
        return data.geom_xmat[self._geoms].reshape(-1, 3, 3) @ SENSOR_IN_GEOM

    def estimate(self, data: mujoco.MjData) -> list[TactileEstimate]:
        f = self.features
        deformation = (data.sensordata[self._idx].reshape(-1, 3, f.n) @ f._st).max(axis=-1)[:, f.order] * f.gain
        fs = self.force_map(deformation)
        fs[:, :2] = np.abs(fs[:, :2])  # shear magnitudes
        fs[:, 2] = np.maximum(fs[:, 2], 0.0)
        rot = data.geom_xmat[self._geoms].reshape(-1, 3, 3)  # columns: geom x (= z_s), geom y (= x_s), geom z (= y_s)
        # f^b = R_s^b f^s with R_s^b = [col1, col2, col0] of the geom rotation
        tang = rot[:, :, 1] * fs[:, 0:1] + rot[:, :, 2] * fs[:, 1:2]
        fb = tang + rot[:, :, 0] * fs[:, 2:3]
        return [TactileEstimate(deformation[i], fs[i], fb[i], float(fs[i, 2]), tang[i]) for i in range(len(fs))]


def friction_cone_ratio(estimate: TactileEstimate, form: str = "coulomb") -> float:
    """One pad's ratio, 'stable' below mu for both forms.

    * ``coulomb``: |f_t| / f_n from the estimated forces (inside the cone when <= mu);
    * ``paper``: sqrt(D_x^2 + D_y^2) / D_z, the inverse of the paper's D_z / sqrt(D_x^2 + D_y^2); compared with
      mu = 0.75 it demands D_z / sqrt(D_x^2 + D_y^2) > 1/mu (the paper's literal D_z / sqrt(...) > mu is this ratio
      below 1/mu = 1.33; see docs/tactile.md).
    Infinite when the pad is not in contact."""
    if form == "coulomb":
        fn = estimate.normal
        return float(np.hypot(estimate.force_sensor[0], estimate.force_sensor[1]) / fn) if fn > MIN_NORMAL \
            else float("inf")
    if form == "paper":
        dx, dy, dz = estimate.deformation
        return float(np.hypot(dx, dy) / dz) if dz > MIN_DEPTH else float("inf")
    raise ValueError(f"unknown friction-cone form {form!r}; valid: {', '.join(FORMS)}")


def slip_ratio(estimates: list[TactileEstimate], form: str = "coulomb") -> float:
    """The friction-cone ratio of the worst pad ('inside the cone' when below mu = 0.75)."""
    return max(friction_cone_ratio(e, form) for e in estimates)
