"""Fitness of candidate paths, eq. (14), for a whole swarm at once.

Every path is the natural cubic spline (1)-(8) through its waypoints, sampled at
omega = 0, d_omega, ..., 1 on every segment (N_s / d_omega + 1 points, knots counted once):

    F = L (1 + N1 + N2)

* L  -- length of the polyline through the samples;
* N1 -- samples inside the seabed, zeta_s > zeta_e - clearance (eq. 58 gives zeta_e;
  ``clearance = 0`` is the paper's rule). Samples above the surface (zeta_s < 0) also
  count: they only occur when depth is optimised (vertical plane, 3-D), never in the
  paper's horizontal case;
* N2 -- samples whose curvature exceeds c_max.

All arithmetic uses the spline code the path follower uses, vectorised over any leading
batch axes. The samples come from [`sample_linear()`][auvlab.model.path.sample_linear], i.e.
``sample_batch(spline_coefficients(P))`` precomputed as one matrix per derivative order
(the spline is linear in its waypoints; the matrices are built by those two functions and
the tests check both routes agree), and the curvature from
[`curvature()`][auvlab.model.path.curvature]. ``reference=True`` takes the direct route.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvlab.model.path import (
    curvature,
    sample_batch,
    sample_linear,
    sampling_matrices,
    spline_coefficients,
)
from auvlab.settings.seabed import Seabed

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class PathScores:
    """Eq. (14) for a batch of paths; every array has the batch shape.

    ``min_clearance`` is min over samples of (zeta_e - zeta_s) in metres (negative when a
    sample is inside the seabed) and ``max_curvature`` the largest sampled curvature (1/m).
    """

    fitness: FloatArray
    length: FloatArray
    n1: IntArray
    n2: IntArray
    max_curvature: FloatArray
    min_clearance: FloatArray

    @property
    def feasible(self) -> NDArray[np.bool_]:
        ok: NDArray[np.bool_] = (self.n1 == 0) & (self.n2 == 0)
        return ok


def sample_paths(waypoints: ArrayLike, d_omega: float, *, planar: bool = False,
                 reference: bool = False) -> tuple[FloatArray, FloatArray]:
    """Positions (..., M, 3) and curvature (..., M) of the splines through ``waypoints``
    (..., N_s + 1, 3) at the sampling of eq. (14), M = N_s / d_omega + 1.

    ``planar=True`` promises every path lies at one depth (the horizontal plane), where
    the 3-D curvature equals the plane curvature of (xi, eta) and is computed as such.
    ``reference=True`` samples through ``sample_batch(spline_coefficients(...))``
    instead of the equivalent precomputed matrices.
    """
    if reference:
        pos, d1, d2 = sample_batch(spline_coefficients(waypoints), d_omega, orders=(0, 1, 2))
    else:
        pos, d1, d2 = sample_linear(waypoints, d_omega, orders=(0, 1, 2))
    if planar:
        return pos, curvature(d1[..., :2], d2[..., :2])
    return pos, curvature(d1, d2)


def score_samples(pos: FloatArray, kappa: FloatArray, seabed: Seabed, c_max: float,
                  clearance: float = 0.0) -> PathScores:
    """Eq. (14) from already sampled paths: ``pos`` (..., M, 3), ``kappa`` (..., M)."""
    step = np.diff(pos, axis=-2)
    length = np.sum(np.sqrt(np.sum(step * step, axis=-1)), axis=-1)
    water = seabed.clearance(pos)  # zeta_e - zeta_s
    inside = (water < clearance) | (pos[..., 2] < 0.0)
    n1 = np.count_nonzero(inside, axis=-1)
    n2 = np.count_nonzero(kappa > c_max, axis=-1)
    fitness = length * (1.0 + n1 + n2)
    return PathScores(fitness=fitness, length=length, n1=n1, n2=n2,
                      max_curvature=np.max(kappa, axis=-1),
                      min_clearance=np.min(water, axis=-1))


def evaluate_paths(waypoints: ArrayLike, seabed: Seabed, d_omega: float = 0.02,
                   c_max: float = 0.1, clearance: float = 0.0, *, planar: bool = False,
                   reference: bool = False) -> PathScores:
    """Fitness (14) of every path in a batch of waypoint sets (..., N_s + 1, 3).

    No loop over paths: the whole swarm is one array computation. ``planar`` and
    ``reference`` as in [`sample_paths()`][auvlab.planning.fitness.sample_paths].
    """
    pos, kappa = sample_paths(waypoints, d_omega, planar=planar, reference=reference)
    return score_samples(pos, kappa, seabed, c_max, clearance)


def _column(a: FloatArray, i: int) -> FloatArray:
    return np.ascontiguousarray(a[..., i])


def swarm_fitness(waypoints: ArrayLike, seabed: Seabed, d_omega: float = 0.02,
                  c_max: float = 0.1, clearance: float = 0.0, *,
                  planar: bool = False) -> FloatArray:
    """Only F = L (1 + N1 + N2) of (14), for the optimiser, which asks for nothing else
    thousands of times per plan: ``evaluate_paths(...).fitness``, bit for bit.

    The samples are the same matrix products as
    [`sample_linear()`][auvlab.model.path.sample_linear]; each coordinate is then
    copied into its own contiguous array (x, y, z instead of (..., M, 3) rows), so every
    later elementwise operation runs on contiguous memory, and the statistics that F does
    not use (max curvature, min clearance) are not formed. Each sum keeps the order
    numpy's reductions over a length-2 or length-3 last axis use, ``(a + b) + c``, and
    the seabed is evaluated by the same [`Seabed.depth()`][auvlab.settings.seabed.Seabed.depth]
    on the same values (tests/test_planning_fitness.py checks equality bit for bit).
    """
    p = np.asarray(waypoints, dtype=float)
    pos, d1, d2 = (m @ p for m in sampling_matrices(p.shape[-2] - 1, d_omega, (0, 1, 2)))
    px, py, pz = _column(pos, 0), _column(pos, 1), _column(pos, 2)
    if planar:
        a0, a1, b0, b1 = _column(d1, 0), _column(d1, 1), _column(d2, 0), _column(d2, 1)
        cross = np.abs(a0 * b1 - a1 * b0)
        speed = np.sqrt(a0 * a0 + a1 * a1)
        with np.errstate(divide="ignore", invalid="ignore"):
            k = cross / speed**3
        kappa = np.where(speed > 0, k, np.inf)
    else:
        kappa = curvature(d1, d2)
    dx, dy, dz = (np.diff(c, axis=-1) for c in (px, py, pz))
    length: FloatArray = np.sum(np.sqrt(dx * dx + dy * dy + dz * dz), axis=-1)
    water = seabed.depth(px, py) - pz
    inside = (water < clearance) | (pz < 0.0)
    n1: IntArray = np.count_nonzero(inside, axis=-1)
    n2: IntArray = np.count_nonzero(kappa > c_max, axis=-1)
    return length * (1.0 + n1 + n2)
