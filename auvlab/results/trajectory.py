"""The record of one closed-loop run: every signal of the paper's Fig. 3 (a)-(r) and more,
sampled at each guidance instant t_k = k T.

Signals (SI units, angles in rad) are named as in the paper; their units, descriptions and
symbols are in one table, [`SIGNAL_INFO`][auvlab.results.trajectory.SIGNAL_INFO], which the CSV,
pandas and xarray exports, the FMU's output variables and figure labels all read.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvlab.errors import ParameterError
from auvlab.results.io import atomic_open


@dataclass(frozen=True)
class Signal:
    """What one logged signal is: SI unit ("" when dimensionless or mixed), description
    and its LaTeX symbol in the paper's notation."""

    unit: str
    description: str
    symbol: str

    def label(self) -> str:
        """Axis label for a figure, e.g. ``$y_e$ (m)``."""
        return f"${self.symbol}$" + (f" ({self.unit})" if self.unit else "")


SIGNAL_INFO: dict[str, Signal] = {
    "t": Signal("s", "time", "t"),
    "xi": Signal("m", "vehicle position xi in {I}", r"\xi"),
    "eta": Signal("m", "vehicle position eta in {I}", r"\eta"),
    "zeta": Signal("m", "vehicle depth zeta in {I} (positive down)", r"\zeta"),
    "theta": Signal("rad", "pitch angle", r"\theta"),
    "psi": Signal("rad", "yaw angle", r"\psi"),
    "u_r": Signal("m/s", "relative surge velocity", r"u_r"),
    "v_r": Signal("m/s", "relative sway velocity", r"v_r"),
    "w_r": Signal("m/s", "relative heave velocity", r"w_r"),
    "q": Signal("rad/s", "pitch rate", r"q"),
    "r": Signal("rad/s", "yaw rate", r"r"),
    "x_e": Signal("m", "along-track Serret-Frenet error (20)", r"x_e"),
    "y_e": Signal("m", "cross-track Serret-Frenet error (20)", r"y_e"),
    "z_e": Signal("m", "vertical Serret-Frenet error (20)", r"z_e"),
    "theta_e": Signal("rad", "pitch error angle (20)", r"\theta_e"),
    "psi_e": Signal("rad", "yaw error angle (20)", r"\psi_e"),
    "theta_ed": Signal("rad", "desired pitch approach angle held on [t_k, t_k+T)", r"\theta_{ed}"),
    "psi_ed": Signal("rad", "desired yaw approach angle held on [t_k, t_k+T)", r"\psi_{ed}"),
    "k_theta": Signal("rad", "stability condition (39)-(40), <= 0 when it holds", r"k_\theta"),
    "k_psi": Signal("rad", "stability condition (39)-(40), <= 0 when it holds", r"k_\psi"),
    "u_F": Signal("m/s", "virtual-target speed (29)", r"u_F"),
    "sigma": Signal("", "path parameter k + omega of the virtual target", r"\sigma"),
    "xi_P": Signal("m", "virtual-target position xi", r"\xi_P"),
    "eta_P": Signal("m", "virtual-target position eta", r"\eta_P"),
    "zeta_P": Signal("m", "virtual-target depth", r"\zeta_P"),
    "theta_F": Signal("rad", "path pitch angle at the target", r"\theta_F"),
    "psi_F": Signal("rad", "path heading at the target", r"\psi_F"),
    "X_tau": Signal("N", "propeller thrust", r"X_\tau"),
    "n_p": Signal("rpm", "propeller speed (47)", r"n_p"),
    "delta_s": Signal("rad", "stern-plane (horizontal rudder) angle", r"\delta_s"),
    "delta_r": Signal("rad", "vertical rudder angle", r"\delta_r"),
    "d_hat_x": Signal("m/s", "observer estimate (26)", r"\hat d_x"),
    "d_hat_u": Signal("m/s2", "surge adaptive estimate (46)", r"\hat d_u"),
    "d_hat_q": Signal("rad/s2", "pitch adaptive estimate (51)", r"\hat d_q"),
    "d_hat_r": Signal("rad/s2", "yaw adaptive estimate (55)", r"\hat d_r"),
    "s1": Signal("", "surge sliding variable (44)", r"s_1"),
    "s2": Signal("", "pitch sliding variable (49)", r"s_2"),
    "s3": Signal("", "yaw sliding variable (53)", r"s_3"),
    "V_surge": Signal("", "Lyapunov function of the surge loop (45)", r"V_2"),
    "V_pitch": Signal("", "Lyapunov function of the pitch loop (50)", r"V_4"),
    "V_yaw": Signal("", "Lyapunov function of the yaw loop (54)", r"V_6"),
    "u_w": Signal("m/s", "wave orbital velocity xi component", r"u_w"),
    "v_w": Signal("m/s", "wave orbital velocity eta component", r"v_w"),
    "w_w": Signal("m/s", "wave orbital velocity zeta component (down)", r"w_w"),
    "qp_time": Signal("s", "wall time of the guidance step", r"t_{QP}"),
    "qp_status": Signal("", "0 = solved, 1 = failed (last command held)", r"\mathrm{status}"),
    "qp_iterations": Signal("", "active-set iterations of the QP (0: LOS)", r"n_{\mathrm{iter}}"),
}
"""The one table of logged signals (column order, unit, description, symbol); the FMU's
outputs, the CSV/pandas/xarray exports and figure labels all read it."""

SIGNALS: tuple[str, ...] = tuple(SIGNAL_INFO)
"""Every logged signal of a run, in column order (units in
[`SIGNAL_INFO`][auvlab.results.trajectory.SIGNAL_INFO])."""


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
    def from_rows(cls, rows: Iterable[Sequence[float]],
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

    @property
    def units(self) -> dict[str, str]:
        """Unit of every signal of this run ("" when dimensionless; "?" when unknown): from
        [`SIGNAL_INFO`][auvlab.results.trajectory.SIGNAL_INFO], else from
        ``meta["units"]`` (as read from a CSV's units line)."""
        extra = self.meta.get("units", {})
        return {n: SIGNAL_INFO[n].unit if n in SIGNAL_INFO else str(extra.get(n, "?"))
                for n in self.signals}

    def to_pandas(self) -> Any:
        """The signals as a ``pandas.DataFrame`` indexed by time ``t`` (s).

        Units are in ``df.attrs["units"]`` (per column) and ``meta`` in
        ``df.attrs["meta"]``. Needs pandas (``pip install "auvlab[data]"``).
        """
        pd = _optional("pandas")
        frame = pd.DataFrame({n: v for n, v in self.signals.items() if n != "t"},
                             index=pd.Index(self.t, name="t"))
        frame.attrs["units"] = {n: u for n, u in self.units.items()}
        frame.attrs["meta"] = dict(self.meta)
        return frame

    def to_xarray(self) -> Any:
        """The signals as an ``xarray.Dataset`` on the time coordinate ``t`` (s).

        Every variable carries ``units`` and ``long_name`` attributes (CF style); the
        dataset's attributes hold ``meta`` (values that are not numbers or text are given
        as text). Needs xarray (``pip install "auvlab[data]"``).
        """
        xr = _optional("xarray")
        variables = {
            n: ("t", v, {"units": self.units[n],
                         "long_name": SIGNAL_INFO[n].description if n in SIGNAL_INFO else n})
            for n, v in self.signals.items() if n != "t"}
        attrs = {k: v if isinstance(v, int | float | str) and not isinstance(v, bool)
                 else str(v) for k, v in self.meta.items()}
        return xr.Dataset(variables, coords={"t": ("t", self.t, {"units": "s",
                                                                   "long_name": "time"})},
                          attrs=attrs)

    def window(self, t_start: float, t_end: float = math.inf) -> Trajectory:
        """The samples with t_start <= t <= t_end."""
        mask = (self.t >= t_start) & (self.t <= t_end)
        return Trajectory({k: v[mask] for k, v in self.signals.items()}, dict(self.meta))

    def to_csv(self, path: str | Path) -> Path:
        """Write all signals as CSV: a header of names, a units line, one row per sample.

        The second line is a comment, ``# units: s,m,m,...``, one unit per column in
        the header's order (an empty cell for a dimensionless signal), so
        ``pandas.read_csv(path, comment="#")`` reads plain names and numbers, and
        [`from_csv()`][auvlab.results.trajectory.Trajectory.from_csv] reads the units back.
        Values are written with ``repr`` (exact round trip; ``inf`` and ``nan`` as such).
        Written to a temporary file in the same folder and renamed, so an interrupted
        write never leaves half a file."""
        names = self.names
        cols = [self.signals[n] for n in names]
        units = self.units
        with atomic_open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            unit_row = [units[n] for n in names]
            unit_row[0] = UNITS_PREFIX + unit_row[0]
            w.writerow(unit_row)
            for i in range(len(self)):
                w.writerow([repr(float(c[i])) for c in cols])
        return Path(path)

    @classmethod
    def from_csv(cls, path: str | Path) -> Trajectory:
        """Read a file written by [`to_csv()`][auvlab.results.trajectory.Trajectory.to_csv]
        (``meta`` is not stored in the CSV). The units line is optional (files written
        before it existed read as well); when present, the unit of each known signal must
        be the one of [`SIGNAL_INFO`][auvlab.results.trajectory.SIGNAL_INFO], and the units
        of other columns are kept in ``meta["units"]``.

        Raises:
            ParameterError: naming the file, row and column of a malformed cell or of a
                unit that differs from the table's.
        """
        rows: list[list[float]] = []
        file_units: dict[str, str] = {}
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            names = tuple(next(reader, ()))
            if not names:
                raise ParameterError(str(path), "empty file", "a CSV with a header row")
            for line, row in enumerate(reader, start=2):
                if line == 2 and row and row[0].startswith(UNITS_PREFIX):
                    file_units = _read_units(path, names, row)
                    continue
                if len(row) != len(names):
                    raise ParameterError(f"{path}:{line}", f"{len(row)} cells",
                                         f"{len(names)} cells, one per column")
                try:
                    rows.append([float(x) for x in row])
                except ValueError:
                    bad = next(i for i, x in enumerate(row) if not _is_float(x))
                    raise ParameterError(f"{path}:{line} column {names[bad]}", row[bad],
                                         "a number") from None
        extra = {n: u for n, u in file_units.items() if n not in SIGNAL_INFO}
        return cls.from_rows(rows, names, {"units": extra} if extra else None)


UNITS_PREFIX = "# units: "
"""Start of the second line of a trajectory CSV, the units of the columns."""


def _read_units(path: str | Path, names: tuple[str, ...], row: list[str]) -> dict[str, str]:
    units = [row[0][len(UNITS_PREFIX):], *row[1:]]
    if len(units) != len(names):
        raise ParameterError(f"{path}:2", f"{len(units)} units",
                             f"{len(names)} units, one per column")
    for name, unit in zip(names, units, strict=True):
        if name in SIGNAL_INFO and unit != SIGNAL_INFO[name].unit:
            raise ParameterError(f"{path}:2 unit of {name}", unit,
                                 f"{SIGNAL_INFO[name].unit!r} (auvlab's unit of {name})")
    return dict(zip(names, units, strict=True))


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _optional(module: str) -> Any:
    """Import an optional dependency or say which extra installs it."""
    try:
        return __import__(module)
    except ImportError as exc:
        raise ImportError(f"{module} is needed for this export: pip install "
                          f"\"auvlab[data]\" (or pip install {module})") from exc
