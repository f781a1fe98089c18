"""Natural cubic spline through waypoints, per-segment parameter omega in [0, 1], eqs. (1)-(8).

Each axis is interpolated on its own (eq. 1): segment k is
``a_k + b_k w + c_k w^2 + d_k w^3`` with w = omega in [0, 1]. The knot slopes D_k solve
the tridiagonal system (8) (natural end conditions (7)), the coefficients follow from (4).

A point on the path is addressed by the global parameter ``sigma = k + omega`` in [0, N_s];
everything here accepts scalar or array ``sigma``. The same code serves the planner (whole
swarms of waypoint sets at once,
[`spline_coefficients()`][auvlab.model.path.spline_coefficients] and
[`sample_batch()`][auvlab.model.path.sample_batch]) and path following
([`NaturalCubicSpline`][auvlab.model.path.NaturalCubicSpline]).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvlab.errors import ParameterError, check_waypoints

FloatArray = NDArray[np.float64]


def solve_tangents(points: ArrayLike) -> FloatArray:
    """Knot slopes D_k of the natural cubic spline, eq. (8), by the Thomas algorithm.

    Args:
        points: waypoints, shape (..., N_s + 1, dim); leading axes are a batch.

    Returns:
        D with the same shape: D[..., k, :] = d(xi_bar)/d(omega) at knot k.
    """
    p = np.asarray(points, dtype=float)
    n = p.shape[-2] - 1
    if n < 1:
        raise ParameterError("waypoints", p.shape[-2], "at least 2 waypoints")
    rhs = np.empty_like(p)
    rhs[..., 0, :] = 3.0 * (p[..., 1, :] - p[..., 0, :])
    rhs[..., n, :] = 3.0 * (p[..., n, :] - p[..., n - 1, :])
    if n > 1:
        rhs[..., 1:n, :] = 3.0 * (p[..., 2:, :] - p[..., :-2, :])
    diag = np.full(n + 1, 4.0)
    diag[0] = diag[n] = 2.0
    # Forward sweep (sub- and super-diagonals are all 1): c'_i = 1 / (b_i - c'_{i-1}).
    cprime = np.empty(n + 1)
    dprime = np.empty_like(rhs)
    cprime[0] = 1.0 / diag[0]
    dprime[..., 0, :] = rhs[..., 0, :] / diag[0]
    for i in range(1, n + 1):
        denom = diag[i] - cprime[i - 1]
        cprime[i] = 1.0 / denom
        dprime[..., i, :] = (rhs[..., i, :] - dprime[..., i - 1, :]) / denom
    D = np.empty_like(rhs)
    D[..., n, :] = dprime[..., n, :]
    for i in range(n - 1, -1, -1):
        D[..., i, :] = dprime[..., i, :] - cprime[i] * D[..., i + 1, :]
    return D


def spline_coefficients(points: ArrayLike) -> FloatArray:
    """Coefficients (a, b, c, d) of every segment, eq. (4).

    Args:
        points: waypoints, shape (..., N_s + 1, dim).

    Returns:
        Array of shape (..., N_s, 4, dim): [..., k, 0] = a_k, ... [..., k, 3] = d_k.
    """
    p = np.asarray(points, dtype=float)
    D = solve_tangents(p)
    dp = p[..., 1:, :] - p[..., :-1, :]
    coeffs = np.empty(p.shape[:-2] + (p.shape[-2] - 1, 4, p.shape[-1]))
    coeffs[..., 0, :] = p[..., :-1, :]
    coeffs[..., 1, :] = D[..., :-1, :]
    coeffs[..., 2, :] = 3.0 * dp - 2.0 * D[..., :-1, :] - D[..., 1:, :]
    coeffs[..., 3, :] = -2.0 * dp + D[..., :-1, :] + D[..., 1:, :]
    return coeffs


def _basis(omega: FloatArray, order: int) -> FloatArray:
    """Rows [1, w, w^2, w^3] differentiated ``order`` times, shape omega.shape + (4,)."""
    w = omega
    one, zero = np.ones_like(w), np.zeros_like(w)
    if order == 0:
        cols = (one, w, w * w, w * w * w)
    elif order == 1:
        cols = (zero, one, 2.0 * w, 3.0 * w * w)
    elif order == 2:
        cols = (zero, zero, 2.0 * one, 6.0 * w)
    elif order == 3:
        cols = (zero, zero, zero, 6.0 * one)
    else:
        cols = (zero, zero, zero, zero)
    return np.stack(cols, axis=-1)


def split_parameter(sigma: ArrayLike, n_segments: int) -> tuple[NDArray[np.intp], FloatArray]:
    """Global parameter sigma in [0, N_s] -> (segment k, omega in [0, 1]).

    sigma = N_s maps to the end of the last segment (k = N_s - 1, omega = 1); values
    outside [0, N_s] extrapolate the first or last segment's cubic.
    """
    s = np.asarray(sigma, dtype=float)
    k = np.clip(np.floor(s).astype(np.intp), 0, n_segments - 1)
    return k, s - k


def sample_batch(coeffs: ArrayLike, d_omega: float, orders: tuple[int, ...] = (0, 1, 2),
                 ) -> list[FloatArray]:
    """Evaluate many splines on the grid omega = 0, d_omega, ..., 1 of every segment.

    This is the sampling of the fitness (14): N_s / d_omega + 1 points per path, the
    shared knots counted once.

    Args:
        coeffs: shape (..., N_s, 4, dim) from
            [`spline_coefficients()`][auvlab.model.path.spline_coefficients].
        d_omega: sampling interval of omega (the paper's 0.02).
        orders: which derivatives to return (0 = position).

    Returns:
        One array per order, shape (..., N_s / d_omega + 1, dim).
    """
    c = np.asarray(coeffs, dtype=float)
    n_seg = c.shape[-3]
    per_seg = round(1.0 / d_omega)
    if per_seg < 1 or not math.isclose(per_seg * d_omega, 1.0, rel_tol=1e-9):
        raise ParameterError("d_omega", d_omega, "1 / n for a whole number n >= 1")
    omega = np.arange(per_seg) / per_seg
    out = []
    for order in orders:
        B = _basis(omega, order)  # (m, 4)
        vals = np.einsum("mj,...kjd->...kmd", B, c)  # (..., N_s, m, dim)
        vals = vals.reshape(c.shape[:-3] + (n_seg * per_seg, c.shape[-1]))
        last = np.einsum("j,...jd->...d", _basis(np.array(1.0), order), c[..., -1, :, :])
        out.append(np.concatenate([vals, last[..., None, :]], axis=-2))
    return out


def curvature(d1: ArrayLike, d2: ArrayLike) -> FloatArray:
    """Curvature |p' x p''| / |p'|^3 of a curve from its first two derivatives (any
    parameter). For 2-D curves (dim = 2) the cross product is the scalar one."""
    a = np.asarray(d1, dtype=float)
    b = np.asarray(d2, dtype=float)
    if a.shape[-1] == 2:
        cross = np.abs(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])
    else:
        cross = np.linalg.norm(np.cross(a, b), axis=-1)
    speed = np.linalg.norm(a, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = cross / speed**3
    return np.where(speed > 0, k, np.inf)


@dataclass(frozen=True)
class PathPoint:
    """Geometry of the path at one parameter value (scalars, SI units, rad)."""

    position: tuple[float, float, float]
    theta_F: float  # path pitch angle, positive nose-up (depth decreasing)
    psi_F: float  # path heading
    dtheta_dsigma: float  # d(theta_F)/d(sigma)
    dpsi_dsigma: float  # d(psi_F)/d(sigma)
    speed: float  # |dp/d(sigma)|, metres per unit of omega (eq. 30's denominator)
    curvature: float  # 1/m


class NaturalCubicSpline:
    """3-D natural cubic spline path through waypoints (xi, eta, zeta), eqs. (1)-(8).

    ``zeta`` is depth (positive down), so the path pitch angle is
    theta_F = atan2(-zeta', sqrt(xi'^2 + eta'^2)) and heading psi_F = atan2(eta', xi').
    """

    def __init__(self, waypoints: ArrayLike) -> None:
        raw = np.asarray(waypoints, dtype=float)
        if raw.ndim != 2 or raw.shape[1] != 3:
            raise ParameterError("waypoints", raw.shape, "an array of shape (N_s + 1, 3)")
        pts = np.array(check_waypoints("waypoints", raw.tolist()))
        self.waypoints: FloatArray = pts
        self.coefficients: FloatArray = spline_coefficients(pts)  # (N_s, 4, 3)
        self.n_segments: int = pts.shape[0] - 1
        # plain-float copy for the scalar hot path of the simulator
        self._coef_list = self.coefficients.tolist()

    @property
    def sigma_end(self) -> float:
        return float(self.n_segments)

    def derivative(self, sigma: ArrayLike, order: int = 0) -> FloatArray:
        """d^order p / d sigma^order at sigma (order 0 = position), shape sigma.shape + (3,)."""
        k, w = split_parameter(sigma, self.n_segments)
        B = _basis(w, order)  # (..., 4)
        out: FloatArray = np.einsum("...j,...jd->...d", B, self.coefficients[k])
        return out

    def position(self, sigma: ArrayLike) -> FloatArray:
        return self.derivative(sigma, 0)

    def curvature(self, sigma: ArrayLike) -> FloatArray:
        return curvature(self.derivative(sigma, 1), self.derivative(sigma, 2))

    def sample(self, d_omega: float = 0.02) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(sigma grid, positions, curvature) at the fitness sampling of eq. (14)."""
        pos, d1, d2 = sample_batch(self.coefficients, d_omega)
        sig = np.linspace(0.0, self.n_segments, pos.shape[0])
        return sig, pos, curvature(d1, d2)

    def length(self, d_omega: float = 0.001) -> float:
        """Polyline length on a fine grid (converges to the arc length as d_omega -> 0)."""
        pos = sample_batch(self.coefficients, d_omega, orders=(0,))[0]
        return float(np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=1)))

    def point(self, sigma: float) -> PathPoint:
        """Geometry at a scalar sigma with plain floats: position, tangent angles and their
        sigma-derivatives, the speed |p'| of eq. (30) and the curvature.

        Written without numpy: the simulator calls it four times per RK4 step.
        """
        n = self.n_segments
        k = int(math.floor(sigma))
        k = 0 if k < 0 else (n - 1 if k > n - 1 else k)
        w = sigma - k
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2), (e0, e1, e2) = self._coef_list[k]
        w2 = w * w
        p = [a0 + b0 * w + c0 * w2 + e0 * w2 * w, a1 + b1 * w + c1 * w2 + e1 * w2 * w,
             a2 + b2 * w + c2 * w2 + e2 * w2 * w]
        d1 = [b0 + 2.0 * c0 * w + 3.0 * e0 * w2, b1 + 2.0 * c1 * w + 3.0 * e1 * w2,
              b2 + 2.0 * c2 * w + 3.0 * e2 * w2]
        d2 = [2.0 * c0 + 6.0 * e0 * w, 2.0 * c1 + 6.0 * e1 * w, 2.0 * c2 + 6.0 * e2 * w]
        return _geometry(p, d1, d2)


def _geometry(p: list[float], d1: list[float], d2: list[float]) -> PathPoint:
    x1, y1, z1 = d1
    x2, y2, z2 = d2
    h2 = x1 * x1 + y1 * y1
    h = math.sqrt(h2)
    speed = math.sqrt(h2 + z1 * z1)
    psi_F = math.atan2(y1, x1)
    theta_F = math.atan2(-z1, h)
    dpsi = (x1 * y2 - y1 * x2) / h2 if h2 > 0.0 else 0.0
    dh = (x1 * x2 + y1 * y2) / h if h > 0.0 else 0.0
    dtheta = (h * (-z2) - (-z1) * dh) / (speed * speed) if speed > 0.0 else 0.0
    cx = y1 * z2 - z1 * y2
    cy = z1 * x2 - x1 * z2
    cz = x1 * y2 - y1 * x2
    kappa = math.sqrt(cx * cx + cy * cy + cz * cz) / speed**3 if speed > 0.0 else math.inf
    return PathPoint((p[0], p[1], p[2]), theta_F, psi_F, dtheta, dpsi, speed, kappa)


# --------------------------------------------------------------------------------------
# Linear sampling operators (added for the planner; nothing above depends on them)
# --------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _sampling_matrices(n_segments: int, d_omega: float, orders: tuple[int, ...]) -> FloatArray:
    eye = np.eye(n_segments + 1)[:, :, None]  # n_segments + 1 unit data sets, dim = 1
    samples = sample_batch(spline_coefficients(eye), d_omega, orders)
    mats = np.stack([s[..., 0].T for s in samples])  # (len(orders), M, N_s + 1)
    mats.setflags(write=False)
    return mats


def sampling_matrices(n_segments: int, d_omega: float,
                      orders: tuple[int, ...] = (0, 1, 2)) -> FloatArray:
    """The sampling of [`sample_batch()`][auvlab.model.path.sample_batch] as matrices acting on
    the waypoints.

    The natural spline (4), (8) is linear in the waypoints, so the samples of every order
    are ``S[order] @ points``: ``sample_batch(spline_coefficients(P), d_omega, orders)[i]``
    equals ``S[i] @ P`` for any P of shape (..., N_s + 1, dim). The matrices are built by
    passing the unit waypoint sets through exactly those two functions (and cached), so
    they are the same spline, only evaluated with one matrix product per order -- what
    the planner needs to score a swarm thousands of times.

    Returns:
        Read-only array (len(orders), N_s / d_omega + 1, N_s + 1).
    """
    if n_segments < 1:
        raise ParameterError("n_segments", n_segments, "an integer >= 1")
    return _sampling_matrices(int(n_segments), float(d_omega), tuple(orders))


def sample_linear(points: ArrayLike, d_omega: float, orders: tuple[int, ...] = (0, 1, 2),
                  ) -> list[FloatArray]:
    """Same result as ``sample_batch(spline_coefficients(points), d_omega, orders)``,
    computed with [`sampling_matrices()`][auvlab.model.path.sampling_matrices]; shapes
    (..., N_s / d_omega + 1, dim)."""
    p = np.asarray(points, dtype=float)
    mats = sampling_matrices(p.shape[-2] - 1, d_omega, orders)
    return [m @ p for m in mats]
