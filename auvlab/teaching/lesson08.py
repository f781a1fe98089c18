"""Lesson 08 exercises: LOS against MPC under waves (Sec. 5.3).

* ``airy_orbital_speed`` — the amplitude of the regular wave's orbital velocity at the
  vehicle's depth from linear (Airy) deep-water theory (the wave of eq. (15)'s v_w).
* ``rudder_ms_reduction`` — the mean square of a rudder angle over the statistics window
  for MPC and LOS and MPC's reduction against LOS, in per cent, of Sec. 5.3.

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


def _airy_variants(H: float, T_w: float, d: float) -> dict[str, float]:
    """The amplitude with typical slips, keyed by mistake (several forms per key)."""
    w = 2.0 * math.pi / T_w
    k = w * w / G
    f = 1.0 / T_w  # cycles per second, not rad/s
    return {
        "full_height": w * H * math.exp(-k * d),
        "displacement": H / 2.0 * math.exp(-k * d),  # the radius, not the speed
        "displacement_full_height": H * math.exp(-k * d),
        "no_decay": w * H / 2.0,
        "growth": w * H / 2.0 * math.exp(k * d),
        "cycle_frequency": f * H / 2.0 * math.exp(-f * f / G * d),
        "cycle_frequency_speed": f * H / 2.0 * math.exp(-k * d),
        "cycle_frequency_k": w * H / 2.0 * math.exp(-f * f / G * d),
        "wave_number": w * H / 2.0 * math.exp(-(w / G) * d),
        "wave_number_w": w * H / 2.0 * math.exp(-w * d),
        "wave_number_gT2": w * H / 2.0 * math.exp(-2.0 * math.pi / (G * T_w * T_w) * d),
        "wave_number_kg": w * H / 2.0 * math.exp(-w * w * G * d),
    }


_AIRY_ORDER = ("displacement", "full_height", "no_decay", "growth", "cycle_frequency",
               "wave_number")


def _base_key(key: str) -> str:
    return next(k for k in _AIRY_ORDER if key == k or key.startswith(k + "_"))


@exercise(
    "airy_orbital_speed", lesson=8,
    title="Amplitude of the wave's orbital velocity at depth d",
    hints=(
        "A regular deep-water wave of height H and period T_w moves each water particle "
        "on a circle, once round per wave period; the circle shrinks with depth.",
        "Two questions: how fast does a point move that goes once round a circle of radius "
        "r in the time T_w, and what is r at the surface for a wave of height H? Then the "
        "depth factor, with k from the dispersion relation.",
        "Steps: the angular frequency from T_w (in rad/s); k from the dispersion relation; "
        "the surface radius from H; the surface speed from radius and angular frequency; "
        "multiply by the depth factor of the lesson.",
    ),
    mistakes={
        "displacement": (
            "Your value is a length, not a speed: H/2 e^{-k d} is the radius of the circle "
            "the particle goes round (its displacement amplitude, in m), not how fast it "
            "moves on it.",
            "A point that goes once round a circle of radius r in the time T_w covers "
            "2 pi r in that time: its speed is r times the angular frequency.",
        ),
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
        "cycle_frequency": (
            "1/T_w is the frequency in cycles per second (Hz); the dispersion relation and "
            "the speed on the circle need the angular frequency in rad/s.",
            "One cycle is a full turn of 2 pi radians: convert 1/T_w to rad/s before using "
            "it, both in the speed and in k.",
        ),
        "wave_number": (
            "The wave number comes from the deep-water dispersion relation, which ties "
            "omega and k through gravity: omega^2 = g k.",
            "Solve omega^2 = g k for k (not k = omega / g, nor omega itself), with omega in "
            "rad/s.",
        ),
        "other": (
            "Your value differs from the amplitude, and not by one of the usual slips "
            "(the radius instead of the speed, H instead of H/2, no decay, the wrong "
            "frequency or wave number). Check your "
            "function at d = 0 first: there it is the surface speed of a particle.",
            "Print omega, k and the depth factor inside your function for H = 1, "
            "T_w = 6, d = 5 and check each against the lesson's relations and units.",
        ),
    },
)
def _check_airy(answer: Any) -> Outcome:
    suspects = set(_airy_variants(*_AIRY_CASES[0]))
    first_bad = ""
    for H, T_w, d in _AIRY_CASES:
        value, bad = call(answer, "airy_orbital_speed", H, T_w, d)
        if bad:
            return bad
        got, bad = as_float(value, f"airy_orbital_speed({H}, {T_w}, {d})")
        if bad:
            return bad
        assert got is not None
        want = _airy(H, T_w, d)
        suspects &= {k for k, v in _airy_variants(H, T_w, d).items()
                     if math.isclose(got, v, rel_tol=1e-3)}
        if not math.isclose(got, want, rel_tol=1e-3) and not first_bad:
            first_bad = (f"airy_orbital_speed({H}, {T_w}, {d}) = {got:.5g} m/s, expected "
                         f"a different value")
    if not first_bad:
        return right("the amplitude matches the Airy closed form on "
                     f"{len(_AIRY_CASES)} waves and depths, including d = 0.")
    keys = {_base_key(k) for k in suspects}
    key = next((k for k in _AIRY_ORDER if k in keys), "other")
    return wrong(first_bad + ".", key)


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


def _ms_variants(t: np.ndarray, x: np.ndarray, w: tuple[float, float]) -> dict[str, float]:
    """The window's mean square and typical slips (whole run, RMS, degrees, mean |x|)."""
    whole = (float(t[0]), float(t[-1]))
    deg2 = (180.0 / math.pi) ** 2
    m = (t >= w[0]) & (t <= w[1])
    out = {"right": _time_average_square(t, x, w)}
    out["whole_run"] = _time_average_square(t, x, whole)
    out["whole_run_samples"] = float(np.mean(x * x))  # differs near a large first sample
    out["rms"] = math.sqrt(out["right"])
    out["rms_whole"] = math.sqrt(out["whole_run"])
    out["degrees"] = out["right"] * deg2
    out["degrees_whole"] = out["whole_run"] * deg2
    out["mean_abs"] = float(np.mean(np.abs(x[m])))
    out["mean_abs_whole"] = float(np.mean(np.abs(x)))
    return out


_MS_ORDER = ("whole_run", "rms", "degrees", "mean_abs")
_RED_ORDER = ("denominator", "reduction_sign", "reduction_scale")


@exercise(
    "rudder_ms_reduction", lesson=8,
    title="Mean square of a rudder angle over the window, and MPC's reduction against LOS",
    hints=(
        "Sec. 5.3 compares how hard each law works a rudder: the average of the squared "
        "angle over the statistics window, then how much smaller MPC's is than LOS's.",
        "Which samples belong to the window, which operation comes before the average "
        "(and is there one after it?), and against which of the two runs is a reduction "
        "measured?",
        "Steps for each run: a boolean mask of the window's samples; the angles as "
        "stored (radians); square, then average. Then the reduction: the difference "
        "of the two, relative to the reference run, in per cent.",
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
        "mean_abs": (
            "The mean square squares each angle before averaging, so large excursions "
            "count more; the mean of |delta| is another statistic (in rad, not rad^2).",
            "Replace the absolute value by the square of each sample, then average.",
        ),
        "denominator": (
            "A reduction is measured against the value you started from: LOS is the "
            "reference, so it goes in the denominator.",
            "Divide the difference by ms_los, not by ms_mpc.",
        ),
        "reduction_sign": (
            "A reduction is positive when MPC uses the rudder less than LOS.",
            "Your reduction has the right size and the wrong sign: which mean square is "
            "subtracted from which?",
        ),
        "reduction_scale": (
            "The reduction is asked in per cent.",
            "Your value is the fraction: scale it to per cent.",
        ),
        "ms_other": (
            "Your mean square differs from the time average of delta^2 over the window, "
            "and not by one of the usual slips (whole run, RMS, degrees, mean |delta|).",
            "Print the number of samples your mask keeps for a window of 60-146 s on a "
            "0.1 s grid (861 with both ends) and the mean of their squares.",
        ),
        "reduction_other": (
            "Your two mean squares are right but the reduction is not 'how much smaller "
            "MPC's is than LOS's, in per cent of LOS's'.",
            "Compute it by hand for ms_mpc = 1, ms_los = 4: the answer is 75.",
        ),
    },
)
def _check_rudder(answer: Any) -> Outcome:
    ms_suspects = set(_MS_ORDER)
    red_suspects = set(_RED_ORDER)
    first_bad, ms_wrong = "", False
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
        case = f"case {i + 1} (window {w[0]:g}-{w[1]:g} s)"
        for got, sig in ((ms_m, c["mpc"]), (ms_l, c["los"])):
            var = _ms_variants(t, sig, w)
            ms_suspects &= {k.removesuffix("_whole").removesuffix("_samples")
                            for k, v in var.items()
                            if k != "right" and math.isclose(got, v, rel_tol=0.01)}
            if not math.isclose(got, var["right"], rel_tol=0.01):
                ms_wrong = True
                first_bad = first_bad or (f"{case}: mean square {got:.4g}, expected about "
                                          f"{var['right']:.4g} rad^2.")
        if ms_wrong:
            continue
        want_red = 100.0 * (1.0 - ms_m / ms_l)
        variants = {"denominator": 100.0 * (ms_l - ms_m) / ms_m, "reduction_sign": -want_red,
                    "reduction_scale": want_red / 100.0}
        red_suspects &= {k for k, v in variants.items() if math.isclose(red, v, rel_tol=0.01)}
        if not math.isclose(red, want_red, rel_tol=0.01, abs_tol=0.1):
            first_bad = first_bad or (f"{case}: reduction {red:.3g} %, expected about "
                                      f"{want_red:.1f} %.")
    if not first_bad:
        return right("the window's mean squares agree with the trapezoidal time average of "
                     "delta^2 within 1 % and the reduction follows, on 3 runs with a "
                     "transient before the window.")
    if ms_wrong:
        key = next((k for k in _MS_ORDER if k in ms_suspects), "ms_other")
    else:
        key = next((k for k in _RED_ORDER if k in red_suspects), "reduction_other")
    return wrong(first_bad, key)
