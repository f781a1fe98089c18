"""Figures of merit of a closed-loop run (the numbers behind Sec. 5.2 and 5.3).

Sec. 5.2 compares how fast and with how much overshoot the errors (20) of MPC and LOS
converge; Sec. 5.3 reports that, in waves, MPC reduces the mean square of the horizontal
and vertical rudder angles by 49 % and 46 % and their integral of square by 73 % and 71 %
against LOS, i.e. ``reduction_percent(mpc, los) = 100 (1 - mpc / los)``. The paper does
not give the window of those statistics;
[`case_metrics()`][auvlab.results.metrics.case_metrics] takes it as an argument.

Small pure functions on arrays, plus [`case_metrics()`][auvlab.results.metrics.case_metrics],
which turns a [`Trajectory`][auvlab.results.trajectory.Trajectory] into a flat
``dict[str, float]`` with these names (``<e>`` is each of x_e, y_e, z_e, theta_e,
psi_e; ``<d>`` each of delta_s, delta_r):

==============================  ============================================================
name                            definition (units of the signal; rad for angles)
==============================  ============================================================
convergence_time_<e>            first time after which |e| <= band until the end of the
                                run (s), whole run; ``inf`` if the last sample is outside
                                or the error stays inside for less than ``min_dwell``
overshoot_<e>                   transient overshoot: before the window starts (whole run
                                without a window), largest excursion of sign opposite to
                                the initial error, i.e. max(0, max(-sign(e0) e)) (0 if
                                none)
rms_<e>                         RMS of e from convergence_time_<e> to the end of the run;
                                ``nan`` if the error never converges (undefined)
rms_window_<e>                  RMS of e over the window
max_abs_window_<e>              max |e| over the window
ms_<d>                          mean square of the rudder angle over the window (rad^2)
var_<d>                         mean square about its window mean, i.e. the variance (rad^2)
is_<d>                          integral of its square over the window (rad^2 s), trapezoid
rudder_activity_<d>             integral of (d delta / dt)^2 over the window (rad^2/s),
                                finite differences between samples
boundary_layer_share            share of window samples with |y_e| < Delta_L and
                                |z_e| < Delta_L (0..1), the boundary layer of (42)
boundary_layer_share_y_e        share with |y_e| < Delta_L
boundary_layer_share_z_e        share with |z_e| < Delta_L
propulsive_energy               integral of X_tau u_r dt over the window (J)
qp_failures                     sum of qp_status over the whole run (count)
mpc_step_median_ms              median of qp_time over the whole run (ms), finite samples
mpc_step_p95_ms                 95th percentile of qp_time (ms)
final_time                      last sample time of the run (s)
window_start, window_end        the window actually used (s)
==============================  ============================================================

[`signal_statistics()`][auvlab.results.metrics.signal_statistics] adds the extremes and
medians the claims of Sec. 5.2 are judged on (the stability condition (40), the bounds
(36) of the commands, the speeds and the sway / heave velocities). The unit of every name
is in one table, [`METRIC_UNITS`][auvlab.results.metrics.METRIC_UNITS]
([`metric_unit()`][auvlab.results.metrics.metric_unit] also knows the ``_whole_run``
variants).

Choices where the paper is silent: convergence is judged on |e| with one ``band`` for the
position errors (m) and ``angle_band`` for the attitude errors (rad, default = band);
"RMS after convergence" starts at the convergence time of that error; convergence, qp
statistics and final_time use the whole run, the overshoot the transient before the
window, all other statistics the window (whole run if ``window is None``). On one
window ``is_<d>`` is about the window length times ``ms_<d>``, so both give the same
reduction; the paper's different figures
(49 % vs 73 %) suggest another reading of one of them, hence ``var_<d>``. See
docs/metrics.md.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvlab.errors import ParameterError, check_finite, check_nonnegative, check_range
from auvlab.results.trajectory import SIGNAL_INFO, Trajectory

FloatArray = NDArray[np.float64]

#: Errors of eq. (20) that get convergence, overshoot and RMS metrics.
ERRORS: tuple[str, ...] = ("x_e", "y_e", "z_e", "theta_e", "psi_e")
#: Rudder angles that get mean-square, integral-of-square and activity metrics.
RUDDERS: tuple[str, ...] = ("delta_s", "delta_r")


def _metric_units() -> dict[str, str]:
    units: dict[str, str] = {}
    for e in ERRORS:
        u = SIGNAL_INFO[e].unit
        units |= {f"convergence_time_{e}": "s", f"overshoot_{e}": u, f"rms_{e}": u,
                  f"rms_window_{e}": u, f"max_abs_window_{e}": u}
    for d in RUDDERS:
        units |= {f"ms_{d}": "rad^2", f"var_{d}": "rad^2", f"is_{d}": "rad^2 s",
                  f"rudder_activity_{d}": "rad^2/s"}
    units |= {"boundary_layer_share": "", "boundary_layer_share_y_e": "",
              "boundary_layer_share_z_e": "", "propulsive_energy": "J", "qp_failures": "",
              "mpc_step_median_ms": "ms", "mpc_step_p95_ms": "ms", "final_time": "s",
              "window_start": "s", "window_end": "s", "convergence_band": "m",
              # signal_statistics()
              "max_stability_condition": "rad", "max_abs_theta_ed": "rad",
              "max_abs_psi_ed": "rad", "median_window_u_r": "m/s", "median_window_u_F": "m/s",
              "max_abs_window_v_r": "m/s", "max_abs_window_w_r": "m/s"}
    return units


METRIC_UNITS: dict[str, str] = _metric_units()
"""Unit of every metric of [`case_metrics()`][auvlab.results.metrics.case_metrics] and
[`signal_statistics()`][auvlab.results.metrics.signal_statistics] ("" = dimensionless: a
share 0..1 or a count); the one place metric units are written."""

WHOLE_RUN = "_whole_run"
"""Suffix of a window statistic recomputed over the whole run (same unit)."""


def metric_unit(name: str) -> str:
    """Unit of the metric ``name`` (a key of
    [`METRIC_UNITS`][auvlab.results.metrics.METRIC_UNITS], optionally with the suffix
    ``_whole_run``).

    Raises:
        ParameterError: for a name that is no metric.
    """
    base = name[: -len(WHOLE_RUN)] if name.endswith(WHOLE_RUN) else name
    try:
        return METRIC_UNITS[base]
    except KeyError:
        raise ParameterError("metric", name, "a metric of auvlab.results.metrics "
                             "(METRIC_UNITS)") from None


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------
def _vector(name: str, x: ArrayLike, min_len: int = 1) -> FloatArray:
    a = np.asarray(x, dtype=float).ravel()
    if a.size < min_len:
        raise ParameterError(name, a.size, f"at least {min_len} sample(s)")
    return a


def _pair(t: ArrayLike, x: ArrayLike, min_len: int = 1) -> tuple[FloatArray, FloatArray]:
    tt = _vector("t", t, min_len)
    xx = _vector("x", x, min_len)
    if tt.shape != xx.shape:
        raise ParameterError("x", xx.size, f"as many samples as t ({tt.size})")
    if tt.size > 1 and not np.all(np.diff(tt) > 0):
        raise ParameterError("t", "not increasing", "strictly increasing sample times")
    return tt, xx


def window_mask(t: ArrayLike, window: tuple[float, float] | None) -> NDArray[np.bool_]:
    """Samples with t0 <= t <= t1 for ``window = (t0, t1)`` (t1 may be inf); all if None.

    Raises ParameterError if the window is not an interval t0 < t1 or holds < 2 samples.
    """
    tt = _vector("t", t)
    if window is None:
        return np.ones(tt.shape, dtype=bool)
    try:
        t0, t1 = (float(w) for w in window)
    except (TypeError, ValueError):
        raise ParameterError("window", window, "a pair (t_start, t_end) of numbers") from None
    check_finite("window[0]", t0)
    if not (t1 > t0):
        raise ParameterError("window", window, "t_start < t_end (t_end may be inf)")
    mask = (tt >= t0) & (tt <= t1)
    if np.count_nonzero(mask) < 2:
        raise ParameterError("window", window, f"an interval holding >= 2 samples of "
                             f"[{tt[0]:g}, {tt[-1]:g}] s")
    return mask


def _trapezoid(t: FloatArray, y: FloatArray) -> float:
    if t.size < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


# --------------------------------------------------------------------------------------
# size of a signal
# --------------------------------------------------------------------------------------
def mean_square(x: ArrayLike) -> float:
    """(1/N) sum x_k^2 over the samples (the paper's "mean square", Sec. 5.3)."""
    a = _vector("x", x)
    return float(np.mean(a * a))


def rms(x: ArrayLike) -> float:
    """Root mean square sqrt((1/N) sum x_k^2); a sine of amplitude A gives A / sqrt 2."""
    return math.sqrt(mean_square(x))


def integral_of_square(t: ArrayLike, x: ArrayLike) -> float:
    """Integral of x(t)^2 dt by the trapezoid rule (the paper's "integral of square")."""
    tt, xx = _pair(t, x)
    return _trapezoid(tt, xx * xx)


# --------------------------------------------------------------------------------------
# transient
# --------------------------------------------------------------------------------------
def convergence_time(t: ArrayLike, e: ArrayLike, band: float) -> float:
    """First time after which |e| <= ``band`` until the end of the record (s).

    Let k be the last sample with |e_k| > band. If there is none, the answer is t_0; if it
    is the last sample, the error has not converged and the answer is ``inf`` (never NaN).
    Otherwise the crossing of |e| = band is interpolated linearly in |e| between samples
    k and k + 1, so e0 exp(-t / tau) gives tau ln(e0 / band) to second order in T.
    """
    tt, ee = _pair(t, e)
    check_nonnegative("band", band)
    a = np.abs(ee)
    out = np.nonzero(a > band)[0]
    if out.size == 0:
        return float(tt[0])
    k = int(out[-1])
    if k == a.size - 1:
        return math.inf
    a0, a1 = a[k], a[k + 1]
    frac = (a0 - band) / (a0 - a1) if a0 > a1 else 1.0
    return float(tt[k] + frac * (tt[k + 1] - tt[k]))


def settling_time(t: ArrayLike, e: ArrayLike, fraction: float = 0.02,
                  floor: float = 0.0) -> float:
    """Convergence time into the relative band max(fraction |e_0|, floor), the classic
    2 % settling time; ``floor`` keeps the band finite when e_0 is (nearly) zero."""
    check_range("fraction", fraction, 0.0, 1.0, low_open=True, high_open=True)
    check_nonnegative("floor", floor)
    ee = _vector("e", e)
    return convergence_time(t, ee, max(fraction * abs(float(ee[0])), floor))


def overshoot(t: ArrayLike, e: ArrayLike) -> float:
    """Largest excursion of sign opposite to the initial error, as a magnitude >= 0.

    The initial sign s is that of the first non-zero sample. The overshoot is
    max(0, max_k(-s e_k)): only samples after the first zero crossing can have -s e > 0,
    so an error that never crosses zero has overshoot 0 (as does an all-zero error).
    Sample-based: the peak between samples is not interpolated.
    """
    _, ee = _pair(t, e)
    nz = np.nonzero(ee)[0]
    if nz.size == 0:
        return 0.0
    s = math.copysign(1.0, float(ee[nz[0]]))
    return max(0.0, float(np.max(-s * ee)))


# --------------------------------------------------------------------------------------
# boundary layer, comparison, energy
# --------------------------------------------------------------------------------------
class BoundaryLayerShare(NamedTuple):
    """Shares (0..1) of samples inside the boundary layer of eq. (42)."""

    both: float  # |y_e| < Delta_L and |z_e| < Delta_L
    y_e: float  # |y_e| < Delta_L
    z_e: float  # |z_e| < Delta_L


def boundary_layer_share(y_e: ArrayLike, z_e: ArrayLike, Delta_L: float,
                         ) -> BoundaryLayerShare:
    """Share of samples with |y_e| < Delta_L and |z_e| < Delta_L (and each alone)."""
    check_range("Delta_L", Delta_L, 0.0, math.inf, low_open=True)
    y = _vector("y_e", y_e)
    z = _vector("z_e", z_e)
    if y.shape != z.shape:
        raise ParameterError("z_e", z.size, f"as many samples as y_e ({y.size})")
    iy = np.abs(y) < Delta_L
    iz = np.abs(z) < Delta_L
    return BoundaryLayerShare(float(np.mean(iy & iz)), float(np.mean(iy)), float(np.mean(iz)))


def reduction_percent(mpc_value: float, los_value: float) -> float:
    """100 (1 - mpc / los): how much smaller the MPC value is than the LOS one, in %
    (Sec. 5.3's 49 %, 46 %, 73 %, 71 %). NaN when undefined (los = 0 or a value not finite).
    """
    m, l_ = float(mpc_value), float(los_value)
    if l_ == 0.0 or not (math.isfinite(m) and math.isfinite(l_)):
        return math.nan
    return 100.0 * (1.0 - m / l_)


def propulsive_energy(t: ArrayLike, X_tau: ArrayLike, u_r: ArrayLike) -> float:
    """Energy proxy of the propeller: integral of X_tau u_r dt (J), trapezoid."""
    tt, x = _pair(t, X_tau)
    _, u = _pair(tt, u_r)
    return _trapezoid(tt, x * u)


def rudder_activity(t: ArrayLike, delta: ArrayLike) -> float:
    """Integral of (d delta / dt)^2 dt (rad^2 / s), with the rate taken as the finite
    difference between samples: sum (delta_{k+1} - delta_k)^2 / (t_{k+1} - t_k)."""
    tt, d = _pair(t, delta, min_len=2)
    return float(np.sum(np.diff(d) ** 2 / np.diff(tt)))


# --------------------------------------------------------------------------------------
# aggregate
# --------------------------------------------------------------------------------------
def _finite_stats_ms(x: FloatArray) -> tuple[float, float]:
    v = x[np.isfinite(x)]
    if v.size == 0:
        return math.nan, math.nan
    return float(np.median(v) * 1e3), float(np.percentile(v, 95) * 1e3)


def case_metrics(traj: Trajectory, window: tuple[float, float] | None = None,
                 band: float = 0.1, Delta_L: float = 0.5, *,
                 angle_band: float | None = None, min_dwell: float = 5.0,
                 ) -> dict[str, float]:
    """Every metric of one run as a flat dict; the names and definitions are in the table
    of this module's docstring (and docs/metrics.md).

    Args:
        traj: the run (signals of
            [`auvlab.results.trajectory.SIGNALS`][auvlab.results.trajectory.SIGNALS]).
        window: (t_start, t_end) for the window statistics, None = the whole run.
        band: convergence band of x_e, y_e, z_e (m), > 0.
        Delta_L: boundary-layer half-width (m), > 0; Sec. 5.3 uses 0.5.
        angle_band: convergence band of theta_e, psi_e (rad), default ``band``.
        min_dwell: an error counts as converged only if it then stays in its band for at
            least this long (s) before the run ends; else its convergence time is inf.
    """
    check_nonnegative("min_dwell", min_dwell)
    check_range("band", band, 0.0, math.inf, low_open=True)
    check_range("Delta_L", Delta_L, 0.0, math.inf, low_open=True)
    a_band = band if angle_band is None else check_range("angle_band", angle_band, 0.0,
                                                         math.inf, low_open=True)
    t = _vector("traj['t']", traj["t"], min_len=2)
    mask = window_mask(t, window)
    tw = t[mask]
    out: dict[str, float] = {}
    for name in ERRORS:
        e = traj[name]
        b = band if name in ("x_e", "y_e", "z_e") else a_band
        tc = convergence_time(t, e, b)
        if t[-1] - tc < min_dwell:
            tc = math.inf  # entered the band just before the end: not evidence of convergence
        out[f"convergence_time_{name}"] = tc
        # transient overshoot: before the window (whole run without one), so late ripple
        # from path curvature or waves is not mistaken for it
        t_transient = window[0] if window is not None else math.inf
        out[f"overshoot_{name}"] = overshoot(t[t < t_transient], e[t < t_transient])
        out[f"rms_{name}"] = rms(e[t >= tc]) if math.isfinite(tc) else math.nan
        out[f"rms_window_{name}"] = rms(e[mask])
        out[f"max_abs_window_{name}"] = float(np.max(np.abs(e[mask])))
    for name in RUDDERS:
        d = traj[name][mask]
        out[f"ms_{name}"] = mean_square(d)
        out[f"var_{name}"] = mean_square(d - np.mean(d))
        out[f"is_{name}"] = integral_of_square(tw, d)
        out[f"rudder_activity_{name}"] = rudder_activity(tw, d)
    share = boundary_layer_share(traj["y_e"][mask], traj["z_e"][mask], Delta_L)
    out["boundary_layer_share"] = share.both
    out["boundary_layer_share_y_e"] = share.y_e
    out["boundary_layer_share_z_e"] = share.z_e
    out["propulsive_energy"] = propulsive_energy(tw, traj["X_tau"][mask], traj["u_r"][mask])
    out["qp_failures"] = float(np.sum(traj["qp_status"]))
    out["mpc_step_median_ms"], out["mpc_step_p95_ms"] = _finite_stats_ms(
        np.asarray(traj["qp_time"], dtype=float))
    out["final_time"] = float(t[-1])
    out["window_start"] = float(tw[0])
    out["window_end"] = float(tw[-1])
    return out


def signal_statistics(traj: Trajectory, window: tuple[float, float] | None = None,
                      ) -> dict[str, float]:
    """Extremes and medians of the commands and velocities (Sec. 5.2's Figs. 3i-o).

    ==========================  ===============================================================
    max_stability_condition     max of k_theta and k_psi over the whole run (rad); (40)
                                holds when it is <= 0
    max_abs_theta_ed            max |theta_ed| over the whole run (rad); bound (36): pi/4
    max_abs_psi_ed              max |psi_ed| over the whole run (rad); bound (36): pi/2
    median_window_u_r           median of u_r over the window (m/s)
    median_window_u_F           median of the target speed u_F over the window (m/s)
    max_abs_window_v_r          max |v_r| over the window (m/s)
    max_abs_window_w_r          max |w_r| over the window (m/s)
    ==========================  ===============================================================

    A NaN sample makes the extreme NaN (numpy's max), so it never passes for small.
    """
    t = _vector("traj['t']", traj["t"], min_len=2)
    mask = window_mask(t, window)
    k_theta, k_psi = float(np.max(traj["k_theta"])), float(np.max(traj["k_psi"]))
    return {
        "max_stability_condition": (math.nan if math.isnan(k_theta) or math.isnan(k_psi)
                                    else max(k_theta, k_psi)),
        "max_abs_theta_ed": float(np.max(np.abs(traj["theta_ed"]))),
        "max_abs_psi_ed": float(np.max(np.abs(traj["psi_ed"]))),
        "median_window_u_r": float(np.median(traj["u_r"][mask])),
        "median_window_u_F": float(np.median(traj["u_F"][mask])),
        "max_abs_window_v_r": float(np.max(np.abs(traj["v_r"][mask]))),
        "max_abs_window_w_r": float(np.max(np.abs(traj["w_r"][mask]))),
    }
