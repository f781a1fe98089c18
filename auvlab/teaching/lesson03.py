"""Lesson 03 exercises and helpers: model quantities of the REMUS 100 model (15)-(18).

* ``trim_thrust(vehicle, u)`` -- the thrust X_tau that holds the surge speed u in (18)
  with d_u = 0; checked against a root of the library's surge acceleration found by
  ``scipy.optimize.brentq`` (no formula involved), at several speeds (one astern) and on
  two vehicles.
* ``pitch_mode(vehicle, u_rd)`` -- natural frequency and damping ratio of the pitch
  channel of (18) linearised about level flight at u_rd; checked against the eigenvalues
  of a finite-difference Jacobian of the library's model.

[`pitch_state_space()`][auvlab.teaching.lesson03.pitch_state_space] gives the lesson the
linearised pitch dynamics of either model (nominal (18) or the coupled plant) as a
``control.StateSpace`` by finite differences, so a pole-zero map can be drawn without
writing the closed form the exercise asks for.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from auvlab.model.vehicle import CoupledPlant, NominalModel
from auvlab.settings.scenario import Remus100
from auvlab.teaching.answers import as_float, as_floats, call
from auvlab.teaching.core import Outcome, exercise, right, wrong

FloatArray = NDArray[np.float64]


def _surge_acceleration(vehicle: Remus100, u: float, X_tau: float) -> float:
    model = NominalModel.from_vehicle(vehicle, u_rd=abs(u) if u else 1.0)
    return model.accelerations(u, 0.0, 0.0, 0.0, 0.0, 0.0, X_tau, 0.0, 0.0)[0]


def _trim_by_root(vehicle: Remus100, u: float) -> float:
    """X_tau with u' = 0 in (18), found numerically (independent of any formula)."""
    return float(brentq(lambda X: _surge_acceleration(vehicle, u, X), -500.0, 500.0,
                        xtol=1e-12))


_TRIM_CASES: tuple[tuple[Remus100, float], ...] = (
    (Remus100(), 1.0),
    (Remus100(), 0.5),
    (replace(Remus100(), X_uu=-2.5, X_udot=-2.0), 1.8),
    (Remus100(), -0.6),
)


@exercise(
    "trim_thrust", lesson=3,
    title="The trim thrust that holds a surge speed in model (18)",
    library=lambda: (NominalModel.trim_thrust, _trim_by_root, _surge_acceleration),
    writes="the trim thrust",
    hints=(
        "Trim means the surge speed does not change: set u_r' = 0 in the first line of "
        "(18) (with d_u = 0) and solve for X_tau.",
        "F_u and F_X share the denominator m - X_udot, so the mass drops out: the thrust "
        "balances the drag force. The nominal model has X_u = 0.",
        "Recipe: write 0 = F_u(u) u + F_X X_tau with F_u from the lesson (X_u = 0); multiply "
        "by m - X_udot; move the drag term to the other side; read the coefficient as "
        "vehicle.X_uu. Check the sign of your result at u > 0 and at u < 0.",
    ),
    mistakes={
        "sign": (
            "Your thrust has the wrong sign: it pushes backwards at forward speed. X_uu is "
            "negative -- it is a drag coefficient -- so which way must the thrust push to "
            "cancel the drag?",
            "In trim the drag and the thrust add up to zero: move the drag term to the other "
            "side of the surge equation before you solve for X_tau.",
        ),
        "per_mass": (
            "Your value is an acceleration, not a force: you kept the factor "
            "1 / (m - X_udot) that F_u and F_X share. A thrust is in newtons.",
            "Divide -F_u u_r by F_X: the mass cancels.",
        ),
        "linear_drag": (
            "Your thrust grows linearly with speed, but the REMUS drag is quadratic: F_u "
            "itself contains |u_r| (look at its numerator in the lesson).",
            "Doubling the speed must quadruple the trim thrust.",
        ),
        "abs_missing": (
            "Right at forward speed, wrong astern: with u_r < 0 the drag pushes forward, so "
            "the trim thrust is negative. u_r^2 loses the sign of the speed.",
            "Write the drag with one factor |u_r| and one factor u_r, as F_u u_r does.",
        ),
        "other": (
            "The thrust does not hold the speed. Evaluate u_r' of (18) with your thrust: it "
            "should be 0.",
        ),
    },
)
def _check_trim(answer: Any) -> Outcome:
    for vehicle, u in _TRIM_CASES:
        out, bad = call(answer, "trim_thrust", vehicle, u)
        if bad:
            return bad
        X, bad = as_float(out, "X_tau")
        if bad:
            return bad
        assert X is not None
        want = _trim_by_root(vehicle, u)
        if math.isclose(X, want, rel_tol=1e-6, abs_tol=1e-9):
            continue
        drag = vehicle.X_uu * u * abs(u)
        variants = {  # u^2 first: astern it coincides with the sign mistake
            "abs_missing": -vehicle.X_uu * u * u,
            "sign": drag,
            "per_mass": -drag / (vehicle.mass - vehicle.X_udot),
            "linear_drag": -vehicle.X_uu * u,
        }
        where = f"at u_r = {u} m/s (X_uu = {vehicle.X_uu}) your X_tau = {X:.4g}"
        for key, value in variants.items():
            if math.isclose(X, value, rel_tol=1e-6, abs_tol=1e-9):
                return wrong(where + ".", key)
        return wrong(where + f", which leaves u_r' = {_surge_acceleration(vehicle, u, X):.3g} "
                             "m/s^2.", "other")
    return right("X_tau holds the speed at 0.5, 1.0 and 1.8 m/s and astern, on two vehicles.")


def _jacobian(f: Any, x0: FloatArray, h: float = 1e-9) -> FloatArray:
    cols = []
    for i in range(x0.size):
        e = np.zeros_like(x0)
        e[i] = h
        cols.append((np.asarray(f(x0 + e)) - np.asarray(f(x0 - e))) / (2 * h))
    return np.array(cols).T


def pitch_state_space(vehicle: Remus100, u_rd: float, model: str = "nominal",
                      ) -> control.StateSpace:
    """Linearised pitch dynamics about level flight at u_rd, input delta_s (rad), output
    theta (rad), by central finite differences of the model's accelerations.

    ``model="nominal"``: eq. (18), states (theta, q). ``model="coupled"``: the coupled
    plant with the surge speed held at u_rd, states (w_r, q, theta) -- heave couples into
    pitch through the Munk moment M_uw u w and the added-mass terms. theta' = q (eq. 15
    with zero roll).
    """
    if model == "nominal":
        nom = NominalModel.from_vehicle(vehicle, u_rd)

        def f(x: FloatArray) -> list[float]:
            th, q, ds = x
            acc = nom.accelerations(u_rd, 0.0, 0.0, q, 0.0, th, 0.0, ds, 0.0)
            return [q, acc[3]]

        J = _jacobian(f, np.zeros(3))
        return control.ss(J[:, :2], J[:, 2:], [[1.0, 0.0]], [[0.0]])
    if model == "coupled":
        cpl = CoupledPlant(vehicle)

        def g(x: FloatArray) -> list[float]:
            w, q, th, ds = x
            acc = cpl.accelerations(u_rd, 0.0, w, q, 0.0, th, 0.0, ds, 0.0)
            return [acc[2], acc[3], q]

        J = _jacobian(g, np.zeros(4))
        return control.ss(J[:, :3], J[:, 3:], [[0.0, 0.0, 1.0]], [[0.0]])
    raise ValueError(f"model must be 'nominal' or 'coupled', not {model!r}")


def _mode_from_eigenvalues(vehicle: Remus100, u_rd: float) -> tuple[float, float]:
    lam = np.linalg.eigvals(pitch_state_space(vehicle, u_rd).A)
    wn = float(np.sqrt(np.prod(lam).real))  # lambda1 lambda2 = omega_n^2
    zeta = float(-np.sum(lam).real / (2.0 * wn))  # lambda1 + lambda2 = -2 zeta omega_n
    return wn, zeta


_PITCH_CASES: tuple[tuple[Remus100, float], ...] = (
    (Remus100(), 1.0),
    (Remus100(), 1.6),  # before 0.5, where the design-speed mistake looks like a factor 2
    (Remus100(), 0.5),
    (replace(Remus100(), z_g=0.03, M_uq=-3.0, I_yy=2.8), 1.2),
)


@exercise(
    "pitch_mode", lesson=3,
    title="Natural frequency and damping of the linearised pitch channel of (18)",
    library=lambda: (pitch_state_space, _mode_from_eigenvalues, _jacobian),
    writes="the linearisation of the pitch line and its standard form",
    hints=(
        "Linearise the pitch line of (18) about theta = 0, q = 0 at the design speed: with "
        "theta' = q it is a second-order system in theta. Compare it with "
        "theta'' + 2 zeta omega_n theta' + omega_n^2 theta = (input).",
        "sin(theta) ~ theta in M_HS = -z_g G sin(theta); F_q at q = 0 keeps only the linear "
        "damping M_q = M_uq u_rd; F_M = 1 / (I_y - M_qdot) (the added inertia counts).",
        "Recipe: write the linearised pitch line as theta'' = a theta' + b theta + c "
        "delta_s; match a and b term by term with the standard form (mind the signs); "
        "solve the match of b for omega_n first, then the match of a for zeta. G is "
        "vehicle.weight. Return the pair (omega_n in rad/s, zeta).",
    ),
    mistakes={
        "added_inertia": (
            "Your frequency uses the rigid-body inertia I_yy alone. Water moves with the "
            "vehicle when it pitches: (18) divides by I_y - M_qdot (the paper prints "
            "'I_y - M_q', meaning the added inertia).",
            "F_M = 1 / (vehicle.I_yy - vehicle.M_qdot); M_qdot is negative, so the total "
            "inertia is larger.",
        ),
        "missing_inertia": (
            "Your omega_n^2 is a moment per radian, not an angular acceleration per radian: "
            "the restoring stiffness must be divided by the pitch inertia, as F_M does.",
            "Every term of the pitch line of (18) is multiplied by F_M: keep that factor in "
            "the coefficient of theta before you compare it with omega_n^2.",
        ),
        "omega_squared": (
            "You returned omega_n^2 where omega_n is asked for (rad/s).",
            "Take the square root of the stiffness over the inertia.",
        ),
        "damping_factor": (
            "Your damping ratio is twice too large: the damping term of the standard form "
            "is 2 zeta omega_n theta'.",
            "Match the coefficient of theta' with all of 2 zeta omega_n, then divide by "
            "both factors that multiply zeta.",
        ),
        "damping_sign": (
            "Your damping ratio is negative, which would mean an unstable, growing "
            "oscillation. F_q(0) = M_uq u_rd / (I_y - M_qdot) is negative (damping), so the "
            "damping ratio of a stable pitch mode must come out positive.",
            "Bring every term to the left-hand side, theta'' (...) theta' (...) theta = "
            "(input), before you compare with the standard form: which sign does F_q carry "
            "there?",
        ),
        "design_speed": (
            "Right at 1 m/s only: the linear pitch damping of the nominal model is the lift "
            "term at the design speed, M_q = M_uq u_rd, so it scales with u_rd.",
            "Use u_rd in F_q; the restoring moment does not depend on speed.",
        ),
        "mass_for_weight": (
            "G in M_HS = -z_g G sin(theta) is the weight, a force in newtons, not the mass in "
            "kg: z_g G is the restoring moment (N m) per radian of pitch.",
            "Check the units of omega_n^2 = stiffness / inertia: N m / (kg m^2) = 1/s^2 only "
            "when the stiffness is a moment. Which attribute of the vehicle is in N? (See "
            "the table of symbols in section 1.)",
        ),
        "swapped": (
            "Your two numbers are in the reverse order: the exercise asks for the pair "
            "(omega_n, zeta), the natural frequency first.",
            "Return a tuple whose first item is omega_n (rad/s) and whose second is the "
            "damping ratio.",
        ),
        "hertz": (
            "Your omega_n is a frequency in Hz (cycles per second). The standard form "
            "theta'' + 2 zeta omega_n theta' + omega_n^2 theta uses the angular frequency, "
            "in rad/s.",
            "omega_n^2 is read straight off the coefficient of theta: no factor 2 pi enters. "
            "2 pi converts only when a frequency in cycles per second is wanted.",
        ),
        "omega_other": (
            "omega_n is off. Write the linearised pitch equation theta'' = a theta' + b theta "
            "+ ... and identify omega_n^2 = -b.",
            "Go term by term: sin(theta) ~ theta turns M_HS into a moment proportional to "
            "theta, and F_M turns that moment into an angular acceleration. Check that your "
            "omega_n^2 comes out in 1/s^2 (rad/s squared).",
        ),
        "zeta_other": (
            "omega_n is right, zeta is off. Identify 2 zeta omega_n with minus the "
            "coefficient of theta' in theta'' = ...",
            "The coefficient of theta' is F_q at q = 0: the quadratic term M_q|q| |q| vanishes "
            "there, the linear damping is the lift term at the design speed, and both are "
            "divided by the pitch inertia with added mass. Then mind the sign and the "
            "factor 2 of the standard form.",
        ),
    },
)
def _check_pitch(answer: Any) -> Outcome:
    for vehicle, u in _PITCH_CASES:
        out, bad = call(answer, "pitch_mode", vehicle, u)
        if bad:
            return bad
        numbers, bad = as_floats(out, ("omega_n", "zeta"))
        if bad:
            return bad
        assert numbers is not None
        wn, zeta = numbers
        want_wn, want_zeta = _mode_from_eigenvalues(vehicle, u)
        where = f"at u_rd = {u} m/s"
        inertia = vehicle.I_yy - vehicle.M_qdot
        stiffness = vehicle.z_g * vehicle.weight
        if not math.isclose(wn, want_wn, rel_tol=1e-4):
            if math.isclose(wn, want_zeta, rel_tol=1e-4) and math.isclose(
                    zeta, want_wn, rel_tol=1e-4):
                return wrong(f"{where} your pair ({wn:.4g}, {zeta:.4g}) is in the order "
                             "(zeta, omega_n).", "swapped")
            variants = {
                "added_inertia": math.sqrt(stiffness / vehicle.I_yy),
                "missing_inertia": math.sqrt(stiffness),
                "omega_squared": stiffness / inertia,
                "mass_for_weight": math.sqrt(vehicle.z_g * vehicle.mass / inertia),
                "hertz": want_wn / (2.0 * math.pi),
            }
            for key, value in variants.items():
                if math.isclose(wn, value, rel_tol=1e-4):
                    return wrong(f"{where} your omega_n = {wn:.4g} rad/s.", key)
            return wrong(f"{where} your omega_n = {wn:.4g} rad/s is off.", "omega_other")
        if math.isclose(zeta, want_zeta, rel_tol=1e-4):
            continue
        F_q = vehicle.M_uq * u / inertia
        variants = {
            "damping_factor": -F_q / want_wn,
            "damping_sign": F_q / (2.0 * want_wn),
            "design_speed": -vehicle.M_uq / inertia / (2.0 * want_wn),
        }
        for key, value in variants.items():
            if math.isclose(zeta, value, rel_tol=1e-4):
                return wrong(f"{where} omega_n is right, your zeta = {zeta:.4g}.", key)
        return wrong(f"{where} omega_n is right, your zeta = {zeta:.4g} is off.",
                     "zeta_other")
    return right("(omega_n, zeta) match the eigenvalues of the linearised (18) at four "
                 "speeds and on a second vehicle.")
