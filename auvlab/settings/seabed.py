"""The seabed of Gaussian hills, eq. (58) of Sec. 5.1: a planner setting and its formula.

    zeta_e(xi, eta) = base_depth - sum_i H_o(i) exp(-k_xi(i) (xi - xi_o(i))^2
                                                   - k_eta(i) (eta - eta_o(i))^2)

``zeta_e`` is the water depth (positive down) at a horizontal position; a point of the
path with depth ``zeta > zeta_e`` is inside the seabed (an obstacle hit, N1 of eq. 14).
A hill taller than ``base_depth`` breaks the surface there (``zeta_e < 0``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvlab.errors import ParameterError, check_finite

FloatArray = NDArray[np.float64]

# The paper's 12 hills (Sec. 5.1, below eq. 58).
PAPER_XI_O = (20.0, 50.0, 80.0, 10.0, 40.0, 70.0, 30.0, 60.0, 90.0, 20.0, 50.0, 80.0)
PAPER_ETA_O = (-80.0, -80.0, -80.0, -60.0, -60.0, -60.0, -40.0, -40.0, -40.0, -20.0, -20.0,
               -20.0)
PAPER_H_O = (11.0, 4.0, 11.0, 8.0, 14.0, 4.0, 4.0, 11.0, 8.0, 11.0, 8.0, 11.0)
PAPER_K = (0.01, 0.05, 0.01, 0.05, 0.02, 0.05, 0.05, 0.01, 0.05, 0.01, 0.05, 0.01)


@dataclass(frozen=True)
class Seabed:
    """A base depth minus a sum of Gaussian hills, eq. (58); defaults are the paper's.

    Attributes:
        xi_o, eta_o: hill centres in the horizontal plane (m).
        H_o: hill heights above the flat bottom (m), >= 0.
        k_xi, k_eta: hill slopes (1/m^2), > 0.
        base_depth: depth of the flat bottom (m), > 0 (the paper's 10 m).
    """

    xi_o: tuple[float, ...] = PAPER_XI_O
    eta_o: tuple[float, ...] = PAPER_ETA_O
    H_o: tuple[float, ...] = PAPER_H_O
    k_xi: tuple[float, ...] = PAPER_K
    k_eta: tuple[float, ...] = PAPER_K
    base_depth: float = 10.0

    def __post_init__(self) -> None:
        names = ("xi_o", "eta_o", "H_o", "k_xi", "k_eta")
        n = None
        for name in names:
            raw = getattr(self, name)
            try:
                vals = tuple(float(v) for v in raw)
            except (TypeError, ValueError):
                raise ParameterError(f"seabed.{name}", raw, "a list of numbers") from None
            for v in vals:
                if not math.isfinite(v):
                    raise ParameterError(f"seabed.{name}", raw, "finite numbers")
            if n is None:
                n = len(vals)
            elif len(vals) != n:
                raise ParameterError(f"seabed.{name}", len(vals),
                                     f"{n} values (one per hill, like seabed.xi_o)")
            object.__setattr__(self, name, vals)
        for name in ("k_xi", "k_eta"):
            if any(v <= 0.0 for v in getattr(self, name)):
                raise ParameterError(f"seabed.{name}", getattr(self, name), "numbers > 0")
        if any(v < 0.0 for v in self.H_o):
            raise ParameterError("seabed.H_o", self.H_o, "numbers >= 0")
        base = check_finite("seabed.base_depth", self.base_depth)
        if base <= 0.0:
            raise ParameterError("seabed.base_depth", self.base_depth, "a finite number > 0")
        object.__setattr__(self, "base_depth", base)

    @functools.cached_property
    def _expansion(self) -> tuple[float, float, FloatArray, FloatArray]:
        """Centre (xc, yc) and the 5 x n_hills matrix C of the expanded exponent (below)."""
        xo = np.asarray(self.xi_o, dtype=np.float64)
        yo = np.asarray(self.eta_o, dtype=np.float64)
        kx = np.asarray(self.k_xi, dtype=np.float64)
        ky = np.asarray(self.k_eta, dtype=np.float64)
        xc = float(xo.mean()) if xo.size else 0.0
        yc = float(yo.mean()) if yo.size else 0.0
        ax, ay = xo - xc, yo - yc
        C = np.stack([-kx, 2.0 * kx * ax, -ky, 2.0 * ky * ay, -kx * ax**2 - ky * ay**2])
        return xc, yc, C, np.asarray(self.H_o, dtype=np.float64)

    @property
    def n_hills(self) -> int:
        return len(self.xi_o)

    def depth(self, xi: ArrayLike, eta: ArrayLike) -> FloatArray:
        """Water depth zeta_e at (xi, eta), eq. (58); broadcasts over any array shapes.

        For speed (the planner calls this ~600 times per plan) each exponent
        -k_xi (xi - xi_o)^2 - k_eta (eta - eta_o)^2 is expanded in powers of the
        coordinates, u = xi - xc and v = eta - yc taken about the mean hill centre, so all
        hills come out of one matrix product [u^2, u, v^2, v, 1] @ C. Exponents below -700
        are clipped (exp would be subnormal, a slow path; the terms dropped are < 1e-300 m).
        """
        xc, yc, C, H = self._expansion
        u, v = np.broadcast_arrays(np.asarray(xi, dtype=np.float64) - xc,
                                   np.asarray(eta, dtype=np.float64) - yc)
        feats = np.stack([u * u, u, v * v, v, np.ones_like(u)], axis=-1)
        expo = feats @ C
        np.maximum(expo, -700.0, out=expo)
        return self.base_depth - np.exp(expo, out=expo) @ H

    def clearance(self, points: ArrayLike) -> FloatArray:
        """zeta_e - zeta of points (..., 3): metres of water below each point (< 0 inside)."""
        p = np.asarray(points, dtype=np.float64)
        return self.depth(p[..., 0], p[..., 1]) - p[..., 2]
