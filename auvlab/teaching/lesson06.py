"""Lesson 06 exercises: the ADSMC loops (44)-(55).

Three exercises:

* ``switching_gain`` -- the small-signal gain (slope) of the switching term
  eps(s) sgn(s), eps = k2 (1 - exp(-k3 |s|)), of (46), (51), (55);
* ``surge_loop_poles`` -- the poles of the surge loop (44)-(46) linearised at trim,
  checked against the eigenvalues of a numerical Jacobian of the library's
  [`surge_law()`][auvlab.model.control.adsmc.surge_law] on the exact model (18);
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

from auvlab.model.control.adsmc import pitch_law, saturated_rate, surge_law
from auvlab.model.vehicle import NominalModel
from auvlab.settings.scenario import ControllerGains, Remus100
from auvlab.teaching.answers import as_array, as_float, call, match_sets
from auvlab.teaching.core import Outcome, exercise, right, wrong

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
    [`surge_law()`][auvlab.model.control.adsmc.surge_law] with the measured acceleration.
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
_SLOPE_CASES: tuple[tuple[float, float, float], ...] = (
    (0.01, 0.2, 30.0), (-0.01, 0.2, 30.0), (0.0, 0.2, 30.0), (1.0, 0.2, 30.0),
    (-0.3, 1.5, 2.0), (5.0, 0.7, 0.1), (-2.0, 0.5, 0.7), (0.1, 0.2, 30.0))


def _slope_variants(s: float, k2: float, k3: float) -> dict[str, float]:
    """d/ds [eps(s) sgn(s)] and typical slips, keyed by mistake ("right" is right)."""
    e = math.exp(-k3 * abs(s))
    sgn = float(np.sign(s))
    return {
        "right": k2 * k3 * e,
        "odd_in_s": k2 * k3 * e * (sgn if s != 0 else 1.0),
        # the same slip written with np.sign, which is 0 at s = 0: either value there
        "odd_in_s_sign0": k2 * k3 * e * sgn,
        "odd_in_s_exp": k2 * k3 * math.exp(-k3 * s),
        "sign_flipped": -k2 * k3 * e,
        "zero_on_surface": k2 * k3 * e * sgn * sgn,
        "missing_k3": k2 * e,
        "missing_k2": k3 * e,
        "term_not_slope": k2 * (1.0 - e) * sgn,
        "term_not_slope_gain": k2 * (1.0 - e),
    }


_SLOPE_ORDER = ("term_not_slope", "sign_flipped", "odd_in_s", "zero_on_surface", "missing_k3",
                "missing_k2")


@exercise(
    "switching_gain", lesson=6,
    title="the small-signal gain d/ds [eps(s) sgn(s)] of the switching term of (46), (51), (55)",
    hints=("A linearisation replaces the switching term eps(s) sgn(s) near a value s by "
           "its slope there: how much the term changes per unit change of s.",
           "Split the term by the sign of s: for s > 0 it is a smooth function of s, for "
           "s < 0 another one; differentiate each (the chain rule through |s|), then look "
           "at the limit s -> 0 from both sides.",
           "Steps: write the term for s > 0 without |s| or sgn; differentiate it; do the "
           "same for s < 0; compare the two results and write them as one expression in "
           "|s|; check that it is even in s and positive."),
    mistakes={
        "term_not_slope": ("You returned the switching term (or the gain eps) itself, not "
                           "its slope: the exercise asks how fast the term changes with s.",
                           "Differentiate eps(s) sgn(s) with respect to s on each side of "
                           "s = 0."),
        "odd_in_s": ("The switching term is odd in s (eps is even, sgn is odd), so its "
                     "slope is even: the same for s and -s.",
                     "Your slope changes sign (or grows) for negative s: on the side s < 0 "
                     "the term is -k2 (1 - e^{k3 s}); differentiate that one."),
        "sign_flipped": ("The switching term rises with s (it pushes s back to zero with "
                         "the minus sign in front of it in the law): its slope is positive.",
                         "Your slope is negative: differentiate 1 - e^{-k3 s} for s > 0 and "
                         "check the sign of each factor."),
        "zero_on_surface": ("Your slope is 0 at s = 0, but eps(s) sgn(s) is continuous and "
                            "rises steeply through s = 0: the derivatives from the left and "
                            "from the right agree there and are not zero.",
                            "Take the limit of your slope for s -> 0+ and s -> 0-: that is "
                            "the value at s = 0 (a product sgn(s)^2 is 0 there, not 1)."),
        "missing_k3": ("The chain rule: the exponent -k3 |s| brings its own factor when "
                       "you differentiate the exponential.",
                       "d/ds e^{-k3 s} = -k3 e^{-k3 s}: one factor k3 is missing."),
        "missing_k2": ("The whole term is scaled by k2; so is its slope.",
                       "Your slope does not scale with k2: compare k2 = 0.2 and k2 = 1.5."),
        "wrong_value": ("Your slope differs from that of eps(s) sgn(s), and not by one of the "
                        "usual slips (sign, a factor k2 or k3, odd in s, zero on the "
                        "surface).",
                        "Check it by a finite difference: (term(s + h) - term(s - h)) / 2h "
                        "with h = 1e-6, for s = 0.1, k2 = 0.2, k3 = 30."),
    },
)
def _check_switching_gain(answer: Any, **_: Any) -> Outcome:
    suspects = set(_slope_variants(*_SLOPE_CASES[0]))
    first_bad = ""
    for s, k2, k3 in _SLOPE_CASES:
        out, bad = call(answer, "switching_gain", s, k2, k3)
        if bad:
            return bad
        val, bad = as_float(out, f"switching_gain({s}, {k2}, {k3})")
        if bad:
            return bad
        assert val is not None
        # independent reference: a central difference of the term itself
        h = 1e-7 * max(1.0, abs(s))

        def term(x: float, k2: float = k2, k3: float = k3) -> float:
            return k2 * (1.0 - math.exp(-k3 * abs(x))) * math.copysign(1.0, x) if x else 0.0

        want = (term(s + h) - term(s - h)) / (2.0 * h)
        suspects &= {k for k, v in _slope_variants(s, k2, k3).items()
                     if math.isclose(val, v, rel_tol=1e-6, abs_tol=1e-12)}
        if not math.isclose(val, want, rel_tol=1e-5, abs_tol=1e-9) and not first_bad:
            first_bad = (f"switching_gain({s}, {k2}, {k3}) = {val:.6g}; the slope of "
                         f"eps(s) sgn(s) there is {want:.6g}.")
    if not first_bad:
        return right("the slope of eps(s) sgn(s) matches a central difference of the term at "
                     "eight points: both signs of s, on and far from the surface, four gain "
                     "sets.")
    keys = {k.removesuffix("_exp").removesuffix("_gain").removesuffix("_sign0")
            for k in suspects}
    return wrong(first_bad, next((k for k in _SLOPE_ORDER if k in keys), "wrong_value"))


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
        "switching_slope": eig([[-c1, 1, 0], [-1, -(k5 + k2), c1], [0, -k4 * c1, 0]]),
        "switching_slope_k3": eig([[-c1, 1, 0], [-1, -(k5 + k3), c1], [0, -k4 * c1, 0]]),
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
        "switching_slope": (
            "Your s1 row has a gain from the switching term, but not its small-signal "
            "gain: near s1 = 0, eps2 sgn(s1) acts on s1 with the slope you found in "
            "Exercise 1 (switching_gain), taken at s = 0.",
            "Evaluate your switching_gain(0, k2, k3) and put that value next to k5; it "
            "scales with both k2 and k3."),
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
                return wrong(msg, key.removesuffix("_k3"))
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
    # q_F left out: theta_e' = q (no q_F) and/or q_d = -k6 theta~ (no q_F)
    tt_dot_0 = log["q"]
    qt_0 = log["q"] + g.k6 * tt
    qt_dot_0 = log["q_dot"] + g.k6 * tt_dot_0
    eps = g.k2 * (1.0 - np.exp(-g.k3 * np.abs(s)))
    closed = -g.k6 * tt * tt - g.k8 * s * s - eps * np.abs(s)
    out = {
        "right": a + b + c + d,
        "drops_q_F": tt * tt_dot_0 + qt * (log["q_dot"] + g.k6 * tt_dot_0) + c + d,
        "drops_q_F_in_q_d": a + qt_0 * qt_dot + c + d,
        "drops_q_F_both": tt * tt_dot_0 + qt_0 * qt_dot_0 + c + d,
        "closed_form": closed - g.c2 * qt * qt,
        "closed_form_no_q_F": closed - g.c2 * qt_0 * qt_0,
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


_BASE = {"d_hat_not_tilde_sign": "d_hat_not_tilde", "k7_factor_times": "k7_factor",
         "drops_q_F_in_q_d": "drops_q_F", "drops_q_F_both": "drops_q_F",
         "closed_form_no_q_F": "closed_form"}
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
           "Steps: (1) the four errors from the log; (2) the derivative of each error, from "
           "the logged rates (q_d' follows from q_d by the same rules); (3) each part of V4 "
           "gives error times its derivative, with the part's own weight; (4) add the four "
           "arrays."),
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
            "law is applied as designed (on the random signals it is not, and where the "
            "fin sits at its limit the law is cut off): elsewhere V4' is whatever the "
            "chain rule gives.",
            "Write V4' from the definition (50) by the chain rule with the logged "
            "derivatives; it then holds at every sample, saturated or not."),
        "drops_q_F": (
            "theta_e = theta - theta_F is measured from the path's pitch angle, which "
            "turns at the rate q_F: theta_e' (written out under (48)) and q_d both "
            "contain q_F. The lesson's run is on a level straight path, where q_F = 0, so "
            "an answer that leaves q_F out (or flips its sign) matches there; the random "
            "signals have q_F != 0.",
            "Look at the two places q_F enters: the derivative of theta~ (theta_ed is "
            "held) and q~ = q - q_d."),
        "wrong_value": (
            "Your V-dot differs from the derivative of V4 (50). Build it one part at a "
            "time and compare each part with a finite difference of that part.",
            "Test each part alone: set all log entries to zero except the ones that part "
            "uses, and compare your V-dot with a finite difference of that part of V4."),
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
                if base == "drops_q_F":
                    return wrong(f"{msg}: it does not respond to q_F as V4 does.", base)
                if base == "closed_form":
                    return wrong(f"{msg}: it is the closed form under (51).", base)
                return wrong(msg + ".", base)
        # not a known slip: does it hold along the run, where q_F = 0?
        run = dict(_reference_run())
        run_log = {k: run[k] for k in LOG_KEYS}
        got_run, bad = call(answer, "pitch_vdot", run_log, ControllerGains())
        if not bad:
            arr = np.asarray(got_run, dtype=float)
            num = run["V_dot_num"]
            if arr.shape == num.shape and np.allclose(arr, num, rtol=1e-5,
                                                      atol=1e-5 * (1.0 + np.max(np.abs(num)))):
                return wrong(msg + ", though it matches the derivative along the run, where "
                             "q_F = 0.", "drops_q_F")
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
