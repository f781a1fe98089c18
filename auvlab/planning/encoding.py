"""Particle encoding, eqs. (12)-(13), and the ways a swarm can start.

A particle is a row of X_PSO (13): the free interior waypoints k = 1..N_s-1, coordinate
by coordinate -- all xi first, then all eta, then all zeta. The endpoints k = 0 and N_s
are fixed. Three planes:

* ``"horizontal"`` (the paper's Sec. 5.1 case, the default): zeta is dropped from (13)
  and every waypoint keeps the depth of the start (start and end must share it);
  D_PSO = 2 (N_s - 1).
* ``"vertical"``: eta is dropped; xi and zeta are optimised and eta follows the vertical
  plane through start and end, eta = eta_0 + (xi - xi_0)(eta_Ns - eta_0)/(xi_Ns - xi_0)
  (just eta = eta_0 when start and end share eta); D_PSO = 2 (N_s - 1).
* ``"3d"``: all three; D_PSO = 3 (N_s - 1).

Initialisation (the paper gives only (12); the start decides almost everything):

* ``"line"`` -- (12) read literally: one r4 ~ U[-0.5, 0.5] per particle and waypoint,
  shared by the coordinates, so every initial waypoint lies *on* the straight line from
  start to end (jittered along it).
* ``"jitter"`` -- (12) with an independent r4 per coordinate: each waypoint is spread in a
  box of +-0.5 (end - start) / N_s around its average point (+-10 m by +-9 m for the
  paper's start and end), so slightly off the line.
* ``"lateral"`` -- (12)'s along-line jitter plus an offset across the line, uniform in
  [-init_spread, init_spread] metres, independently per particle and waypoint (horizontal
  perpendicular; in the vertical plane the offset is in depth, in [-init_depth_spread,
  init_depth_spread]; in 3-D both).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvlab.errors import ParameterError, check_choice
from auvlab.settings.planner import INITIALISATIONS, PLANES

FloatArray = NDArray[np.float64]

_AXES = {"horizontal": (0, 1), "vertical": (0, 2), "3d": (0, 1, 2)}


@dataclass(frozen=True)
class Encoding:
    """Map between particle rows (13) and waypoint arrays (N_s + 1, 3)."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    n_segments: int
    plane: str = "horizontal"

    def __post_init__(self) -> None:
        check_choice("plane", self.plane, PLANES)
        if self.n_segments < 2:
            raise ParameterError("n_segments", self.n_segments, "an integer >= 2")
        if self.plane == "vertical" and self.start[0] == self.end[0]:
            raise ParameterError("end", self.end, "xi different from the start's in the "
                                 "vertical plane (the plane is spanned along xi)")

    @property
    def axes(self) -> tuple[int, ...]:
        """Optimised coordinates (0 = xi, 1 = eta, 2 = zeta)."""
        return _AXES[self.plane]

    @property
    def n_free(self) -> int:
        """Free waypoints N_s - 1."""
        return self.n_segments - 1

    @property
    def dimension(self) -> int:
        """D_PSO, the number of columns of (13)."""
        return len(self.axes) * self.n_free

    def average_points(self) -> FloatArray:
        """The N_s - 1 equally spaced points of (12) with r4 = 0, shape (N_s - 1, 3)."""
        s = np.arange(1, self.n_segments) / self.n_segments
        p0 = np.asarray(self.start, dtype=np.float64)
        p1 = np.asarray(self.end, dtype=np.float64)
        return p0 + s[:, None] * (p1 - p0)

    def decode(self, x: ArrayLike) -> FloatArray:
        """Particle rows (..., D_PSO) -> waypoints (..., N_s + 1, 3), endpoints included."""
        x = np.asarray(x, dtype=float)
        batch = x.shape[:-1]
        if x.shape[-1] != self.dimension:
            raise ParameterError("particle", x.shape, f"rows of length D_PSO = {self.dimension}")
        free = np.empty(batch + (self.n_free, 3))
        cols = x.reshape(batch + (len(self.axes), self.n_free))
        for j, ax in enumerate(self.axes):
            free[..., ax] = cols[..., j, :]
        if self.plane == "horizontal":
            free[..., 2] = self.start[2]
        elif self.plane == "vertical":
            slope = (self.end[1] - self.start[1]) / (self.end[0] - self.start[0])
            free[..., 1] = self.start[1] + (free[..., 0] - self.start[0]) * slope
        out = np.empty(batch + (self.n_segments + 1, 3))
        out[..., 0, :] = self.start
        out[..., -1, :] = self.end
        out[..., 1:-1, :] = free
        return out

    def encode(self, waypoints: ArrayLike) -> FloatArray:
        """Waypoints (..., N_s + 1, 3) -> particle rows (..., D_PSO) (drops fixed parts)."""
        w = np.asarray(waypoints, dtype=float)
        free = w[..., 1:-1, :]
        parts = [free[..., ax] for ax in self.axes]
        return np.concatenate(parts, axis=-1)

    def initial_positions(self, n_particles: int, rng: np.random.Generator, init: str,
                          spread: float = 25.0, depth_spread: float = 2.0) -> FloatArray:
        """Initial X_PSO (n_particles, D_PSO) by the chosen scheme (see module doc)."""
        check_choice("init", init, INITIALISATIONS)
        m = self.n_free
        k = np.arange(1, self.n_segments)
        p0, p1 = np.asarray(self.start), np.asarray(self.end)
        step = (p1 - p0) / self.n_segments
        if init == "jitter":
            r4 = rng.uniform(-0.5, 0.5, size=(n_particles, m, 3))
        else:
            r4 = np.repeat(rng.uniform(-0.5, 0.5, size=(n_particles, m, 1)), 3, axis=-1)
        pts = p0 + (k[None, :, None] + r4) * step  # eq. (12)
        if init == "lateral":
            if self.plane in ("horizontal", "3d"):
                across = np.array([-(p1 - p0)[1], (p1 - p0)[0], 0.0])
                norm = np.linalg.norm(across)
                across = across / norm if norm > 0 else np.array([0.0, 1.0, 0.0])
                off = rng.uniform(-spread, spread, size=(n_particles, m, 1))
                pts = pts + off * across
            if self.plane in ("vertical", "3d"):
                pts[..., 2] += rng.uniform(-depth_spread, depth_spread, size=(n_particles, m))
        return self.encode(np.concatenate(
            [np.broadcast_to(p0, (n_particles, 1, 3)), pts,
             np.broadcast_to(p1, (n_particles, 1, 3))], axis=1))
