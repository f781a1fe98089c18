"""The record of one closed-loop run: every signal of the paper's Fig. 3 (a)-(r) and more,
sampled at each guidance instant t_k = k T.

Signals (SI units, rad) are named as in the paper:

=============  ==========================================================================
name           meaning
=============  ==========================================================================
t              time (s)
xi eta zeta    vehicle position in {I} (m), zeta = depth
theta psi      pitch and yaw (rad)
u_r v_r w_r    relative surge, sway, heave velocities (m/s)
q r            pitch and yaw rates (rad/s)
x_e y_e z_e    Serret-Frenet position errors (20) (m)
theta_e psi_e  attitude errors (20) (rad)
theta_ed       desired approach angles from the guidance law (rad), held over [t_k, t_k+T)
psi_ed
k_theta k_psi  stability-condition values of (39)-(40), <= 0 when the condition holds
u_F            virtual-target speed (29) (m/s)
sigma          path parameter k + omega of the virtual target
xi_P eta_P     virtual-target position (m)
zeta_P
theta_F psi_F  path tangent angles at the target (rad)
X_tau          propeller thrust (N)
n_p            propeller speed (47) (rpm)
delta_s        horizontal (stern-plane) rudder angle (rad)
delta_r        vertical rudder angle (rad)
d_hat_x        observer estimate (26) (m/s)
d_hat_u d_hat_q d_hat_r   ADSMC adaptive estimates (46), (51), (55)
s1 s2 s3       sliding variables (44), (49), (53)
V_surge V_pitch V_yaw     Lyapunov functions (45), (50), (54) of the three loops
u_w v_w w_w    wave orbital velocity at the vehicle in {I} (m/s)
qp_time        wall time of the guidance step (s)
qp_status      0 = solved, 1 = failed (previous command held)
qp_iterations  active-set iterations of the QP (0 for LOS)
=============  ==========================================================================
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvlab.errors import ParameterError
from auvlab.io import atomic_open

SIGNALS: tuple[str, ...] = (
    "t", "xi", "eta", "zeta", "theta", "psi", "u_r", "v_r", "w_r", "q", "r",
    "x_e", "y_e", "z_e", "theta_e", "psi_e", "theta_ed", "psi_ed", "k_theta", "k_psi",
    "u_F", "sigma", "xi_P", "eta_P", "zeta_P", "theta_F", "psi_F",
    "X_tau", "n_p", "delta_s", "delta_r",
    "d_hat_x", "d_hat_u", "d_hat_q", "d_hat_r", "s1", "s2", "s3",
    "V_surge", "V_pitch", "V_yaw", "u_w", "v_w", "w_w",
    "qp_time", "qp_status", "qp_iterations",
)
"""Every logged signal of a run, in column order (units in the signals table)."""


@dataclass
class Trajectory:
    """Signals of a run, one numpy array per name (all the same length).

    ``meta`` holds what the run was (scenario name, guidance law, counts of QP failures,
    whether the target reached the end of the path, the reason the run stopped).
    """

    signals: dict[str, NDArray[np.float64]]
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        lengths = {len(v) for v in self.signals.values()}
        if len(lengths) > 1:
            raise ValueError(f"signals have different lengths: {sorted(lengths)}")

    @classmethod
    def from_rows(cls, rows: Iterable[Mapping[str, float]] | Iterable[tuple[float, ...]],
                  names: tuple[str, ...] = SIGNALS, meta: dict[str, Any] | None = None,
                  ) -> Trajectory:
        data = np.asarray(list(rows), dtype=float).reshape(-1, len(names))
        return cls({n: data[:, i].copy() for i, n in enumerate(names)}, dict(meta or {}))

    @property
    def t(self) -> NDArray[np.float64]:
        return self.signals["t"]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.signals)

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.signals[name]

    def __len__(self) -> int:
        return len(self.t)

    def window(self, t_start: float, t_end: float = math.inf) -> Trajectory:
        """The samples with t_start <= t <= t_end."""
        mask = (self.t >= t_start) & (self.t <= t_end)
        return Trajectory({k: v[mask] for k, v in self.signals.items()}, dict(self.meta))

    def to_csv(self, path: str | Path) -> Path:
        """Write all signals as CSV (header = names). Written to a temporary file in the
        same folder and renamed, so an interrupted write never leaves half a file."""
        names = self.names
        cols = [self.signals[n] for n in names]
        with atomic_open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for i in range(len(self)):
                w.writerow([repr(float(c[i])) for c in cols])
        return Path(path)

    @classmethod
    def from_csv(cls, path: str | Path) -> Trajectory:
        """Read a file written by [`to_csv()`][auvlab.trajectory.Trajectory.to_csv]
        (``meta`` is not stored in the CSV).

        Raises:
            ParameterError: naming the file, row and column of a malformed cell.
        """
        rows: list[list[float]] = []
        with open(path, newline="") as fh:
            reader = csv.reader(fh)
            names = tuple(next(reader, ()))
            if not names:
                raise ParameterError(str(path), "empty file", "a CSV with a header row")
            for line, row in enumerate(reader, start=2):
                if len(row) != len(names):
                    raise ParameterError(f"{path}:{line}", f"{len(row)} cells",
                                         f"{len(names)} cells, one per column")
                try:
                    rows.append([float(x) for x in row])
                except ValueError:
                    bad = next(i for i, x in enumerate(row) if not _is_float(x))
                    raise ParameterError(f"{path}:{line} column {names[bad]}", row[bad],
                                         "a number") from None
        return cls.from_rows(rows, names)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
