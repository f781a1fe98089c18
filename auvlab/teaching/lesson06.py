"""Lesson 06 exercises: the ADSMC loops (44)-(55).

Three exercises:

* ``switching_gain`` -- the gain eps = k2 (1 - exp(-k3 |s|)) of (46), (51), (55);
* ``surge_loop_poles`` -- the poles of the surge loop (44)-(46) linearised at trim,
  checked against the eigenvalues of a numerical Jacobian of the library's
  [`surge_law()`][auvlab.controllers.adsmc.surge_law] on the exact model (18);
* ``pitch_vdot`` -- the derivative of the pitch loop's Lyapunov function V4 (50) as a
  function of logged signals, checked on random signals against the chain rule and along
  a simulated run against a numerical derivative of V4 and the closed form printed
  under (51).

Helpers the lesson uses: [`surge_loop_jacobian()`][auvlab.teaching.lesson06.surge_loop_jacobian]
and [`pitch_run()`][auvlab.teaching.lesson06.pitch_run] (the pitch loop alone, with fin
saturation and anti-windup, on the exact model plus a constant disturbance).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvlab.controllers.adsmc import pitch_law, saturated_rate, surge_law
from auvlab.params import ControllerGains, Remus100
from auvlab.teaching.answers import as_array, as_float, call, match_sets
from auvlab.teaching.core import Outcome, exercise, right, wrong
from auvlab.vehicle.remus100 import NominalModel

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------------------
# helpers: linearisation and the pitch loop alone
# --------------------------------------------------------------------------------------
def _jacobian(f: Callable[[FloatArray], FloatArray], x0: FloatArray,
              h: float = 1e-6) -> FloatArray:
    cols = []
    for e in np.eye(x0.size):
        cols.append((f(x0 + h * e) - f(x0 - h * e)) / (2.0 * h))
    return np.column_stack(cols)


def surge_loop_jacobian(gains: ControllerGains | None = None, u_rd: float = 1.0,
                        vehicle: Remus100 | None = None) -> FloatArray:
    """Jacobian of the surge loop (44)-(46) on the exact model (18) at trim.

    State (u_r, X_tau, d_hat_u), plant u_r' = F_u(u_r) u_r + F_X X_tau (d_u constant, so
    it drops out of the Jacobian), controller
    [`surge_law()`][auvlab.controllers.adsmc.surge_law] with the measured acceleration.
    Central differences of the library code: independent of any derivation by hand.
    """
    g = gains or ControllerGains()
    model = NominalModel.from_vehicle(vehicle or Remus100(), u_rd)

    def f(x: FloatArray) -> FloatArray:
        u, X, dh = x
        u_dot = model.F_u(u) * u + model.F_X * X
        out = surge_law(u, u_dot, X, dh, u_rd, model, g)
        return np.array([u_dot, out.actuator_rate, out.estimate_rate])

    return _jacobian(f, np.array([u_rd, model.trim_thrust(u_rd), 0.0]))


def pitch_run(gains: ControllerGains | None = None, theta_ed: float = 0.35,
              d_q: float = 0.02, duration: float = 20.0, dt: float = 0.01,
              u_rd: float = 1.0, vehicle: Remus100 | None = None) -> dict[str, FloatArray]:
    """The pitch loop (48)-(51) alone, flown on the exact model (18) plus a constant
    unknown pitch acceleration ``d_q`` (rad/s^2), after a step of the command
    ``theta_ed`` (rad) on a level straight path (theta_F = q_F = 0, theta_e = theta).

    The fin state delta_s is integrated with the simulator's anti-windup (its rate is
    zeroed at the limit when it pushes outward, and adaptation is frozen there), by RK4
    with step ``dt``. Returns a log of arrays, one entry per step: ``t``, ``theta_e``,
    ``theta_ed``, ``q``, ``q_dot``, ``q_F``, ``s2``, ``s2_dot``, ``d_q``, ``d_hat_q``,
    ``d_hat_q_dot``, ``delta_s``, ``V`` (V4 of (50), from the library), ``V_dot_num``
    (derivative of V4 along the state derivative, by central differences),
    ``V_dot_closed`` (-k6 th~^2 - c2 q~^2 - k8 s2^2 - eps3 |s2|, printed under (51)) and
    ``saturated`` (1.0 where the fin is held at its limit).
    """
    g = gains or ControllerGains()
    veh = vehicle or Remus100()
    model = NominalModel.from_vehicle(veh, u_rd)
    lim = veh.fin_limit
    kd = model.fin_gain_pitch(u_rd)

    def evaluate(x: FloatArray) -> tuple[FloatArray, Any, float, bool]:
        th, q, ds, dh = x
        q_dot = (model.F_q(q) * q + model.F_M * model.restoring_moment(th)
                 + model.F_M * kd * ds + d_q)
        out = pitch_law(th, th, theta_ed, q, q_dot, 0.0, ds, dh, u_rd, 0.0, model, g)
        rate = saturated_rate(ds, out.actuator_rate, -lim, lim)
        held = rate != out.actuator_rate
        est = 0.0 if held else out.estimate_rate
        return np.array([q, q_dot, rate, est]), out, q_dot, held

    x = np.zeros(4)
    n = int(round(duration / dt))
    keys = ("t", "theta_e", "theta_ed", "q", "q_dot", "q_F", "s2", "s2_dot", "d_q",
            "d_hat_q", "d_hat_q_dot", "delta_s", "V", "V_dot_num", "V_dot_closed",
            "saturated")
    log: dict[str, list[float]] = {k: [] for k in keys}
    h = 1e-6
    for k in range(n + 1):
        f, out, q_dot, held = evaluate(x)
        _, plus, _, _ = evaluate(x + h * f)
        _, minus, _, _ = evaluate(x - h * f)
        th, q, ds, dh = x
        tt = th - theta_ed
        qt = q + g.k6 * tt
        eps3 = g.k2 * (1.0 - math.exp(-g.k3 * abs(out.s)))
        row = (k * dt, th, theta_ed, q, q_dot, 0.0, out.s, (plus.s - minus.s) / (2 * h),
               d_q, dh, f[3], ds, out.V, (plus.V - minus.V) / (2 * h),
               -g.k6 * tt * tt - g.c2 * qt * qt - g.k8 * out.s ** 2 - eps3 * abs(out.s),
               1.0 if (held or abs(ds) >= lim - 1e-9) else 0.0)
        for key, value in zip(keys, row, strict=True):
            log[key].append(float(value))
        if k == n:
            break
        k1 = f
        k2 = evaluate(x + 0.5 * dt * k1)[0]
        k3 = evaluate(x + 0.5 * dt * k2)[0]
        k4 = evaluate(x + dt * k3)[0]
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        x[2] = min(max(x[2], -lim), lim)
    return {key: np.asarray(vals) for key, vals in log.items()}


# --------------------------------------------------------------------------------------
# Exercise: the switching gain
# --------------------------------------------------------------------------------------
@exercise(
    "switching_gain", lesson=6,
    title="the switching gain eps = k2 (1 - exp(-k3 |s|)) of (46), (51), (55)",
    hints=("The gain must vanish on the sliding surface and approach k2 far from it, on "
           "both sides of the surface.",
           "Evaluate your function at s = 0, s = 0.01, s = -0.01 and s = 100 and compare "
           "with what the gain should be there.",
           "It is one line: k2 times (one minus an exponential); the exponent is negative "
           "for every s != 0."),
    mistakes={
        "odd_in_s": ("A gain is a size: it must be the same for s and -s. The sign of s "
                     "is supplied separately, by sgn(s1) in the law.",
                     "Your value for negative s is what the formula gives when the sign of "
                     "s is kept inside the exponent. Which operation makes s non-negative?"),
        "sign_flipped": ("The gain multiplies sgn(s) with a minus sign in front in the law, "
                         "so it must itself be non-negative: it pushes s back to zero.",
                         "Yours is negative away from s = 0: look at which of the two terms "
                         "inside the bracket is the larger one."),
        "k3_misplaced": ("k3 sets how fast the gain rises from 0 to k2 as |s| grows: it "
                         "multiplies |s| in the exponent.",
                         "Compare your values at k3 = 2 and k3 = 30 for the same s: a "
                         "larger k3 should give a gain closer to k2."),
        "missing_k2": ("Far from the surface the gain should equal k2 (0.2 in the paper), "
                       "not 1.",
                       "Check your value at s = 100: it should be k2."),
        "wrong_value": ("Compare your function with the formula at a few points; the "
                        "message shows the first point where they differ.",
                        "eps(0) must be 0, eps(large |s|) must be k2, and eps must rise "
                        "monotonically with |s|."),
    },
)
def _check_switching_gain(answer: Any, **_: Any) -> Outcome:
    cases = ((0.0, 0.2, 30.0), (0.01, 0.2, 30.0), (-0.01, 0.2, 30.0), (1.0, 0.2, 30.0),
             (-0.3, 1.5, 2.0), (5.0, 0.7, 0.1), (-2.0, 0.5, 0.7), (100.0, 0.2, 30.0))
    for s, k2, k3 in cases:
        out, bad = call(answer, "switching_gain", s, k2, k3)
        if bad:
            return bad
        val, bad = as_float(out, f"switching_gain({s}, {k2}, {k3})")
        if bad:
            return bad
        assert val is not None
        want = k2 * (1.0 - math.exp(-k3 * abs(s)))
        if math.isclose(val, want, rel_tol=1e-9, abs_tol=1e-12):
            continue
        msg = f"switching_gain({s}, {k2}, {k3}) = {val:.6g}, expected {want:.6g}."

        def near(x: float, v: float = val) -> bool:
            return math.isclose(v, x, rel_tol=1e-6, abs_tol=1e-12)

        if s < 0 and near(k2 * (1.0 - math.exp(-k3 * s))) or near(-want):
            key = "odd_in_s" if s < 0 and not near(-want) else "sign_flipped"
        elif near(k2 * (1.0 - math.exp(-abs(s) / k3))) or near(k2 * (1.0 - math.exp(-abs(s)))):
            key = "k3_misplaced"
        elif near(1.0 - math.exp(-k3 * abs(s))):
            key = "missing_k2"
        else:
            key = "wrong_value"
        return wrong(msg, key)
    return right("eps = k2 (1 - exp(-k3 |s|)) at eight points: both signs of s, on and far "
                 "from the surface, three gain sets.")


# --------------------------------------------------------------------------------------
# Exercise: the poles of the linearised surge loop
# --------------------------------------------------------------------------------------
def _surge_candidates(c1: float, k2: float, k3: float, k4: float,
                      k5: float) -> dict[str, FloatArray]:
    """Eigenvalues of the linearised surge loop with typical slips, keyed by mistake."""
    k = k5 + k2 * k3

    def eig(rows: list[list[float]]) -> FloatArray:
        return np.linalg.eigvals(np.array(rows, dtype=float))

    return {
        "no_switching_term": eig([[-c1, 1, 0], [-1, -k5, c1], [0, -k4 * c1, 0]]),
        "no_cross_term": eig([[-c1, 1, 0], [0, -k, c1], [0, -k4 * c1, 0]]),
        "no_estimate_error": eig([[-c1, 1, 0], [-1, -k, 0], [0, -k4 * c1, 0]]),
        "adaptation_sign": eig([[-c1, 1, 0], [-1, -k, c1], [0, k4 * c1, 0]]),
    }


@exercise(
    "surge_loop_poles", lesson=6,
    title="poles of the surge loop (44)-(46) linearised near the sliding surface",
    hints=("Use the state (u~, s1, d~_u). Write u~' from the definition (44) of s1, then "
           "differentiate s1 and insert the law (46); most terms cancel.",
           "Near s1 = 0 the switching term eps2 sgn(s1) behaves like a linear gain on s1: "
           "expand k2 (1 - exp(-k3 |s1|)) sgn(s1) to first order.",
           "With d_u constant, d~_u' = -d_hat_u'. Put the three derivatives as rows of a "
           "3x3 matrix and return its eigenvalues."),
    mistakes={
        "no_switching_term": (
            "Your loop is slower than the real one in s1: the switching term eps2 sgn(s1) "
            "also pulls s1 to zero, and near the surface it acts like a linear gain.",
            "Expand eps2 sgn(s1) = k2 (1 - exp(-k3 |s1|)) sgn(s1) for small s1: what "
            "multiplies s1?"),
        "no_cross_term": (
            "The term -u~ in the law (46) was put there to cancel the cross term u~ s1 of "
            "V2-dot; it stays in s1'.",
            "In the row of s1' there is an entry in the column of u~."),
        "no_estimate_error": (
            "The estimate error d~_u = d_u - d_hat_u does not cancel in s1': the law uses "
            "d_hat_u where the plant has d_u.",
            "In the row of s1' there is an entry in the column of d~_u; it is the factor "
            "in front of d_hat_u inside the law's bracket."),
        "adaptation_sign": (
            "d~_u = d_u - d_hat_u, and d_u is constant: how does d~_u change when d_hat_u "
            "grows?",
            "The row of d~_u' is minus the adaptive law (46)."),
        "wrong_poles": (
            "The poles differ from those of the linearised loop. Derive the three rows "
            "one at a time and check each against the definitions (44)-(46).",
            "s1 = c1 u~ + u~', so u~' = s1 - c1 u~. For s1', differentiate (44) and use "
            "F_X X_tau' from (46).",
            "The matrix has seven non-zero entries (two in the first row, three in the "
            "second, one in the third)."),
        "count": ("The loop has three states (u~, s1, d~_u), so three poles.",),
    },
)
def _check_surge_loop_poles(answer: Any, **_: Any) -> Outcome:
    paper = ControllerGains()
    sets = (paper, replace(paper, c1=1.0, k2=0.5, k3=4.0, k4=0.8, k5=0.6),
            replace(paper, c1=3.0, k2=0.1, k3=10.0, k4=0.05, k5=2.0))
    for g in sets:
        args = (g.c1, g.k2, g.k3, g.k4, g.k5)
        out, bad = call(answer, "surge_loop_poles", *args)
        if bad:
            return bad
        p, bad = as_array(out, "the poles", complex_ok=True)
        if bad:
            return bad
        assert p is not None
        p = p.ravel()
        if p.size != 3:
            return wrong(f"surge_loop_poles{args} returned {p.size} values.", "count")
        want = np.linalg.eigvals(surge_loop_jacobian(g))
        if match_sets(p, want) <= 1e-4:
            continue
        msg = (f"for (c1, k2, k3, k4, k5) = {args} the poles {np.round(p, 4)} differ from "
               f"those of the linearised loop.")
        for key, cand in _surge_candidates(*args).items():
            if match_sets(p, cand) <= 1e-6:
                return wrong(msg, key)
        return wrong(msg, "wrong_poles")
    return right("the three poles match a numerical linearisation of surge_law on (18) "
                 "for three gain sets (the paper's and two others).")


# --------------------------------------------------------------------------------------
# Exercise: V4-dot of the pitch loop
# --------------------------------------------------------------------------------------
LOG_KEYS: tuple[str, ...] = ("theta_e", "theta_ed", "q", "q_dot", "q_F", "s2", "s2_dot",
                             "d_q", "d_hat_q", "d_hat_q_dot")
"""The logged signals a learner's ``pitch_vdot(log, gains)`` may read."""


def _vdot_variants(log: dict[str, FloatArray], g: ControllerGains) -> dict[str, FloatArray]:
    """The chain-rule V4-dot and typical slips, keyed by mistake (``"right"`` is right)."""
    tt = log["theta_e"] - log["theta_ed"]
    tt_dot = log["q"] - log["q_F"]
    qt = log["q"] - log["q_F"] + g.k6 * tt
    qt_dot = log["q_dot"] + g.k6 * tt_dot
    qt_m = log["q"] - log["q_F"] - g.k6 * tt
    qt_m_dot = log["q_dot"] - g.k6 * tt_dot
    dt_ = log["d_q"] - log["d_hat_q"]
    dh, dh_dot = log["d_hat_q"], log["d_hat_q_dot"]
    s, s_dot = log["s2"], log["s2_dot"]
    a, b, c, d = tt * tt_dot, qt * qt_dot, -dt_ * dh_dot / g.k7, s * s_dot
    out = {
        "right": a + b + c + d,
        "adaptation_sign": a + b - c + d,
        "d_hat_not_tilde": a + b - dh * dh_dot / g.k7 + d,
        "d_hat_not_tilde_sign": a + b + dh * dh_dot / g.k7 + d,
        "k7_factor": a + b - dt_ * dh_dot + d,
        "k7_factor_times": a + b - dt_ * dh_dot * g.k7 + d,
        "q_d_sign": a + qt_m * qt_m_dot + c + d,
        "missing_theta": b + c + d,
        "missing_q": a + c + d,
        "missing_adaptation": a + b + d,
        "missing_s": a + b + c,
        "factor_half": 0.5 * (a + b + c + d),
        "factor_two": 2.0 * (a + b + c + d),
    }
    return out


_BASE = {"d_hat_not_tilde_sign": "d_hat_not_tilde", "k7_factor_times": "k7_factor"}
_MISSING = {"missing_theta": "the theta~ part (48)", "missing_q": "the q~ part",
            "missing_adaptation": "the estimate-error part", "missing_s": "the s2 part"}


def _synthetic_logs() -> list[tuple[dict[str, FloatArray], ControllerGains]]:
    rng = np.random.default_rng(50)
    paper = ControllerGains()
    out = []
    for g in (paper, replace(paper, k6=0.7, k7=2.5, c2=1.1, k8=0.4),
              replace(paper, k6=0.05, k7=0.4)):
        log = {k: rng.normal(scale=0.5, size=40) for k in LOG_KEYS}
        out.append((log, g))
    return out


@lru_cache(maxsize=1)
def _reference_run() -> tuple[tuple[str, FloatArray], ...]:
    return tuple(pitch_run(duration=12.0, dt=0.02).items())


@exercise(
    "pitch_vdot", lesson=6,
    title="V4-dot of the pitch loop (50) from the logged signals, and its sign along a run",
    hints=("V4 of (50) is a sum of four squares, each halved (one divided by k7). The "
           "derivative of (1/2) x^2 along a run is x times x'.",
           "Build theta~, q~ and d~_q from the log first (q_d is defined under (48)), then "
           "their derivatives: theta_ed is held, q_F' is neglected, d_q is constant.",
           "V4' = th~ th~' + q~ q~' + (1/k7) d~ d~' + s2 s2', with th~' = q - q_F, "
           "q~' = q' - q_d', d~' = -(the adaptive rate)."),
    mistakes={
        "adaptation_sign": (
            "The estimate error is d~ = d - d_hat. With d constant, how does d~ change when "
            "the estimate moves?",
            "d~' is the negative of the logged adaptive rate d_hat_q_dot."),
        "d_hat_not_tilde": (
            "V4 weighs the estimation *error* d~ = d - d_hat, not the estimate: it is the "
            "error that must shrink.",
            "The log holds both the true d_q (known in simulation) and d_hat_q: form their "
            "difference."),
        "k7_factor": (
            "The adaptation part of V4 is d~^2 / (2 k7), not d~^2 / 2: k7 is the "
            "adaptation gain, and dividing by it is what makes the cross terms cancel.",
            "Compare your adaptation term at k7 = 0.1 and k7 = 2.5: it should scale as "
            "1/k7."),
        "q_d_sign": (
            "The desired pitch rate under (48) is q_d = theta_ed' + q_F - k6 theta~: a "
            "positive pitch error asks for a negative rate.",
            "So q~ = q - q_d = q - q_F + k6 theta~ (theta_ed' = 0 between samples)."),
        "missing_term": (
            "V4 = V3 + (1/2) q~^2 + d~^2/(2 k7) + (1/2) s2^2 and V3 = (1/2) theta~^2: "
            "every one of the four parts changes along the run.",
            "The message names the part your V-dot does not respond to."),
        "factor": (
            "The derivative of (1/2) x^2 is x x' (the 1/2 and the 2 cancel), not "
            "(1/2) x x' or 2 x x'.",),
        "closed_form": (
            "Your function is the closed form printed under (51). It holds only where the "
            "law is applied as designed; where the fin sits at its limit the law is cut "
            "off and V4' is whatever the chain rule gives.",
            "Write V4' from the definition (50) by the chain rule with the logged "
            "derivatives; it then holds at every sample, saturated or not."),
        "wrong_value": (
            "Your V-dot differs from the derivative of V4 (50). Build it one part at a "
            "time and compare each part with a finite difference of that part.",
            "th~ = theta_e - theta_ed, th~' = q - q_F; q~ = q - q_d; d~ = d_q - d_hat_q; "
            "each part of V4 contributes (part) x (its derivative)."),
        "bad_log_use": (
            "Use only the log entries listed in the lesson; arrays go in, one array of "
            "the same length comes out.",),
    },
)
def _check_pitch_vdot(answer: Any, **_: Any) -> Outcome:
    for log, g in _synthetic_logs():
        out, bad = call(answer, "pitch_vdot", dict(log), g)
        if bad:
            if bad.mistake == "raised" and "KeyError" in bad.message:
                return wrong(bad.message, "bad_log_use")
            return bad
        got, bad = as_array(out, "pitch_vdot(log, gains)", (log["q"].size,))
        if bad:
            return bad
        assert got is not None
        variants = _vdot_variants(log, g)
        scale = 1.0 + np.max(np.abs(variants["right"]))
        if np.max(np.abs(got - variants["right"])) <= 1e-8 * scale:
            continue
        msg = "on random signals your V-dot differs from the derivative of V4 (50)"
        for key, val in variants.items():
            if key != "right" and np.max(np.abs(got - val)) <= 1e-8 * scale:
                base = _BASE.get(key, key)
                if base in _MISSING:
                    return wrong(f"{msg}: it does not respond to {_MISSING[base]} of V4.",
                                 "missing_term")
                if base.startswith("factor"):
                    return wrong(f"{msg} by a constant factor.", "factor")
                return wrong(msg + ".", base)
        run = dict(_reference_run())
        run_log = {k: run[k] for k in LOG_KEYS}
        got_run, bad = call(answer, "pitch_vdot", run_log, ControllerGains())
        free = run["saturated"] < 0.5
        if not bad:
            arr = np.asarray(got_run, dtype=float)
            if arr.shape == free.shape and np.allclose(arr[free], run["V_dot_closed"][free],
                                                       rtol=1e-6, atol=1e-9):
                return wrong(msg + " (it matches the closed form where the fin is free).",
                             "closed_form")
        return wrong(msg + ".", "wrong_value")
    # along the run: against the numerical derivative of V4 and the closed form
    run = dict(_reference_run())
    run_log = {k: run[k] for k in LOG_KEYS}
    out, bad = call(answer, "pitch_vdot", run_log, ControllerGains())
    if bad:
        return bad
    got, bad = as_array(out, "pitch_vdot(log, gains)", run["t"].shape)
    if bad:
        return bad
    assert got is not None
    num, closed, sat = run["V_dot_num"], run["V_dot_closed"], run["saturated"] > 0.5
    err_num = float(np.max(np.abs(got - num)))
    err_closed = float(np.max(np.abs(got[~sat] - closed[~sat])))
    if err_num > 1e-5 * (1.0 + np.max(np.abs(num))):
        return wrong(f"along the run your V-dot differs from the numerical derivative of "
                     f"V4 by up to {err_num:.2g}.", "wrong_value")
    pos_sat = int(np.sum(got[sat] > 1e-9))
    return right(
        f"matches the chain rule on random signals (three gain sets), the numerical "
        f"derivative of V4 along a 12 s run (max difference {err_num:.1e}) and the closed "
        f"form of (51) on the {int(np.sum(~sat))} samples with the fin free (max difference "
        f"{err_closed:.1e}); there its largest value is {np.max(got[~sat]):+.2e} (<= 0), "
        f"while {pos_sat} of the {int(np.sum(sat))} saturated samples have V4' > 0.")
