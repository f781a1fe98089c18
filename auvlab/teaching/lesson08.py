"""Lesson 08 exercises: LOS against MPC under waves (Sec. 5.3).

* ``airy_orbital_speed`` — the amplitude of the regular wave's orbital velocity at the
  vehicle's depth, (omega H / 2) e^{-k d} with the deep-water dispersion omega^2 = g k
  (the wave of eq. (15)'s v_w).
* ``rudder_ms_reduction`` — the mean square of a rudder angle over the statistics window
  for MPC and LOS and the reduction 100 (1 - MS_MPC / MS_LOS) of Sec. 5.3.

Both checkers compare with independent computations: a closed form evaluated here for
the first, and for the second the time average (1/(t1 - t0)) * integral of delta^2 dt by
the trapezoid rule (docs/metrics.md), which on uniformly sampled signals agrees with the
sample mean (1/N) sum delta_k^2 to a fraction of a per cent.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auvlab.teaching.answers import as_array, as_float, as_pair, call
from auvlab.teaching.core import Outcome, exercise, right, wrong

G = 9.81  # m/s^2

# ------------------------------------------------------------------ orbital speed
_AIRY_CASES: tuple[tuple[float, float, float], ...] = (
    (1.0, 6.0, 5.0),  # the lesson's wave at the path depth
    (2.0, 8.0, 3.0),
    (0.5, 4.0, 10.0),
    (1.5, 10.0, 0.0),
)


def _airy(H: float, T_w: float, d: float, g: float = G) -> float:
    omega = 2.0 * math.pi / T_w
    k = omega * omega / g
    return omega * H / 2.0 * math.exp(-k * d)


@exercise(
    "airy_orbital_speed", lesson=8,
    title="Amplitude of the wave's orbital velocity at depth d",
    hints=(
        "A regular deep-water wave of height H and period T_w moves each water particle "
        "on a circle whose radius shrinks exponentially with depth.",
        "At the surface the particle speed is the radius (H/2) times omega = 2 pi / T_w; "
        "below, it decays as e^{-k d}, with k from the dispersion relation.",
        "omega = 2 pi / T_w, k = omega^2 / g, then multiply omega H/2 by exp(-k d).",
    ),
    mistakes={
        "full_height": (
            "H is the crest-to-trough height; the particle circle has radius H/2 (the "
            "amplitude), not H.",
            "Your value is twice the right one on every case.",
        ),
        "no_decay": (
            "The wave's motion dies out with depth: a vehicle 5 m down feels much less "
            "than a swimmer at the surface.",
            "Your value matches the surface speed; multiply by the depth factor e^{-k d}.",
        ),
        "growth": (
            "Depth d is positive downward and the motion must shrink with it: check the "
            "sign in the exponent.",
            "Your value grows with depth (e^{+k d}); it must decay.",
        ),
        "wave_number": (
            "The wave number comes from the deep-water dispersion relation, which ties "
            "omega and k through gravity: omega^2 = g k.",
            "Solve omega^2 = g k for k (not k = omega / g, nor 2 pi / T_w).",
        ),
    },
)
def _check_airy(answer: Any) -> Outcome:
    for H, T_w, d in _AIRY_CASES:
        value, bad = call(answer, "airy_orbital_speed", H, T_w, d)
        if bad:
            return bad
        got, bad = as_float(value, f"airy_orbital_speed({H}, {T_w}, {d})")
        if bad:
            return bad
        assert got is not None
        want = _airy(H, T_w, d)
        if math.isclose(got, want, rel_tol=1e-3):
            continue
        omega = 2.0 * math.pi / T_w
        k = omega * omega / G
        shown = f"airy_orbital_speed({H}, {T_w}, {d}) = {got:.5g} m/s"
        if math.isclose(got, 2.0 * want, rel_tol=1e-3):
            return wrong(f"{shown}, twice the expected amplitude.", "full_height")
        if d > 0 and math.isclose(got, omega * H / 2.0 * math.exp(k * d), rel_tol=1e-3):
            return wrong(f"{shown}: it grows with depth.", "growth")
        if d > 0 and math.isclose(got, omega * H / 2.0, rel_tol=1e-3):
            return wrong(f"{shown}: that is the speed at the surface.", "no_decay")
        for k_bad in (omega / G, 2.0 * math.pi / T_w, 2.0 * math.pi / (G * T_w * T_w)):
            for h in (H / 2.0, H):
                if math.isclose(got, omega * h * math.exp(-k_bad * d), rel_tol=1e-3):
                    return wrong(f"{shown}: the depth decay uses another wave number.",
                                 "wave_number")
        return wrong(f"{shown}, expected a different value (m/s).", "wave_number")
    return right("the amplitude (omega H/2) e^{-k d} with omega^2 = g k matches on "
                 f"{len(_AIRY_CASES)} waves and depths, including d = 0.")


# ------------------------------------------------------------------ rudder statistic
def _time_average_square(t: np.ndarray, x: np.ndarray, window: tuple[float, float]) -> float:
    """(1/(t1 - t0)) * integral of x^2 dt over the window's samples (trapezoid)."""
    m = (t >= window[0]) & (t <= window[1])
    tt, yy = t[m], x[m] ** 2
    return float(np.sum(0.5 * (yy[1:] + yy[:-1]) * np.diff(tt)) / (tt[-1] - tt[0]))


def _rudder_cases() -> list[dict[str, Any]]:
    """Synthetic runs: a large transient before the window, a small ripple in it."""
    rng = np.random.default_rng(8)
    cases = []
    for n, t_end, w0 in ((1461, 146.0, 60.0), (901, 90.0, 30.0), (1201, 120.0, 45.0)):
        t = np.linspace(0.0, t_end, n)
        trans = np.exp(-t / 8.0)
        d_los = (0.3 * trans * np.cos(1.3 * t) + 0.05 * np.sin(2 * np.pi * t / 6.0)
                 + 0.01 * rng.standard_normal(n))
        d_mpc = (0.2 * trans * np.cos(0.9 * t) + 0.02 * np.sin(2 * np.pi * t / 6.0 + 0.4)
                 + 0.004 * rng.standard_normal(n))
        cases.append({"t": t, "mpc": d_mpc, "los": d_los, "window": (w0, t_end)})
    return cases


@exercise(
    "rudder_ms_reduction", lesson=8,
    title="Mean square of a rudder angle over the window, and MPC's reduction against LOS",
    hints=(
        "Sec. 5.3 compares how hard each law works a rudder: the average of the squared "
        "angle over the statistics window, then how much smaller MPC's is than LOS's.",
        "Pick the samples with t0 <= t <= t1, square them (in radians) and average; "
        "do it for both runs.",
        "ms = mean(delta[mask]**2) for each run; reduction = 100 * (1 - ms_mpc / ms_los).",
    ),
    mistakes={
        "whole_run": (
            "The statistic is taken over the window (t0, t1) only: the initial approach, "
            "where both laws work hard, is left out.",
            "Build a boolean mask (t >= t0) & (t <= t1) and use only those samples.",
        ),
        "rms": (
            "Mean square and root mean square differ by a square root; the paper's figure "
            "is the mean square (rad^2), whose reduction is larger than the RMS's.",
            "Do not take the square root of the average.",
        ),
        "degrees": (
            "The trajectories hold angles in radians and the statistic is in rad^2; "
            "converting to degrees first multiplies it by (180/pi)^2.",
            "Square and average the angles as they are stored.",
        ),
        "denominator": (
            "A reduction is measured against the value you started from: LOS is the "
            "reference, so it goes in the denominator.",
            "Divide the difference by ms_los, not by ms_mpc.",
        ),
        "reduction_sign": (
            "A reduction is positive when MPC uses the rudder less than LOS.",
            "Check the sign: 100 (1 - ms_mpc/ms_los) is positive when ms_mpc < ms_los.",
        ),
        "reduction_scale": (
            "The reduction is asked in per cent.",
            "Multiply the fraction 1 - ms_mpc/ms_los by 100.",
        ),
    },
)
def _check_rudder(answer: Any) -> Outcome:
    for i, c in enumerate(_rudder_cases()):
        t, w = c["t"], c["window"]
        value, bad = call(answer, "rudder_ms_reduction", t, c["mpc"], t, c["los"], w)
        if bad:
            return bad
        triple, bad = as_pair(value, "(ms_mpc, ms_los, reduction_percent)", 3)
        if bad:
            return bad
        assert triple is not None
        arr, bad = as_array(list(triple), "the three values", (3,))
        if bad:
            return bad
        assert arr is not None
        ms_m, ms_l, red = (float(v) for v in arr)
        want_m = _time_average_square(t, c["mpc"], w)
        want_l = _time_average_square(t, c["los"], w)
        whole = (t[0], t[-1])
        case = f"case {i + 1} (window {w[0]:g}-{w[1]:g} s)"
        for got, want, sig in ((ms_m, want_m, c["mpc"]), (ms_l, want_l, c["los"])):
            if math.isclose(got, want, rel_tol=0.01):
                continue
            if math.isclose(got, _time_average_square(t, sig, whole), rel_tol=0.01):
                return wrong(f"{case}: {got:.4g} is the mean square over the whole run.",
                             "whole_run")
            if math.isclose(got, math.sqrt(want), rel_tol=0.01) or math.isclose(
                    got, math.sqrt(_time_average_square(t, sig, whole)), rel_tol=0.01):
                return wrong(f"{case}: {got:.4g} rad is a root mean square.", "rms")
            if math.isclose(got, want * (180.0 / math.pi) ** 2, rel_tol=0.01) or math.isclose(
                    got, _time_average_square(t, sig, whole) * (180 / math.pi) ** 2,
                    rel_tol=0.01):
                return wrong(f"{case}: {got:.4g} looks like deg^2.", "degrees")
            return wrong(f"{case}: mean square {got:.4g}, expected about {want:.4g} rad^2.",
                         "whole_run")
        want_red = 100.0 * (1.0 - want_m / want_l)
        if math.isclose(red, want_red, rel_tol=0.01, abs_tol=0.1):
            continue
        if math.isclose(red, 100.0 * (want_l - want_m) / want_m, rel_tol=0.01):
            return wrong(f"{case}: reduction {red:.1f} %, measured against MPC.",
                         "denominator")
        if math.isclose(red, -want_red, rel_tol=0.01):
            return wrong(f"{case}: reduction {red:.1f} % has the wrong sign.",
                         "reduction_sign")
        if math.isclose(red, want_red / 100.0, rel_tol=0.01):
            return wrong(f"{case}: reduction {red:.3f} is a fraction.", "reduction_scale")
        return wrong(f"{case}: reduction {red:.1f} %, expected about {want_red:.1f} %.",
                     "denominator")
    return right("the window's mean squares agree with the trapezoidal time average of "
                 "delta^2 within 1 % and the reduction 100 (1 - MS_MPC/MS_LOS) follows, "
                 "on 3 runs with a transient before the window.")

