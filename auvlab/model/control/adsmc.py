"""Adaptive dynamical sliding-mode controllers (ADSMC) of Sec. 4.3, eqs. (44)-(55).

*Dynamic* sliding mode: each law gives the time derivative of its actuator state
(X_tau, delta_s, delta_r), which the simulator integrates; this is what keeps the fins
smooth. Each law here is rebuilt from the V-dot line printed under it in the paper (the
printed laws lose several dots), so that along the exact model (18) with d constant

    V2' = -c1 u~^2 - k5 s1^2 - eps2 |s1|                       (surge, 45-46)
    V4' = -k6 th~^2 - c2 q~^2 - k8 s2^2 - eps3 |s2|            (pitch, 50-51)
    V6' = -k9 ps~^2 - c3 r~^2 - k11 s3^2 - eps4 |s3|           (yaw,   54-55)

Measurements. The sliding variables contain the error rates (u~', q~', r~'), i.e. the
body accelerations; the laws take them as measured (an IMU), in the simulator the plant's
own accelerations. The estimate d_hat enters only inside the c_i(...) term, as printed.

Choices where the paper is silent (see docs/theory.md):

* the held guidance commands theta_ed, psi_ed have zero derivative between samples (their
  impulses at each sample instant are ignored);
* the path frame rates q_F, r_F are fed forward, their time derivatives neglected (they
  vary with the curvature's rate of change, small on a planned spline);
* k_delta = M_uuds u_r^2 (pitch) and N_uudr u_r^2 (yaw) depend on u_r, so the laws carry
  the d(k_delta)/dt delta term the paper's constant k_delta hides.

Each function returns the actuator rate, the adaptive-estimate rate, the sliding variable
and the loop's Lyapunov function (the latter uses the true lumped disturbance, which is
known here because the accelerations are measured).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from auvlab.model.control.sliding import sign, switching_gain
from auvlab.model.vehicle import NominalModel
from auvlab.settings.scenario import ControllerGains


class LoopOutput(NamedTuple):
    """What one ADSMC loop returns each evaluation."""

    actuator_rate: float  # X_tau', delta_s' or delta_r'
    estimate_rate: float  # d_hat'
    s: float  # sliding variable
    V: float  # Lyapunov function of the loop
    disturbance: float  # true lumped d of the channel (measured acceleration - model)


def surge_law(
    u_r: float, u_dot: float, X_tau: float, d_hat_u: float, u_rd: float,
    model: NominalModel, gains: ControllerGains,
) -> LoopOutput:
    """Eqs. (44)-(46): s1 = c1 u~ + u~', with u~ = u_r - u_rd.

    X_tau' = (1/F_X) [-c1 (F_u u_r + F_X X_tau + d_hat_u) - d(F_u u_r)/dt - u~
                      - k5 s1 - eps2 sgn(s1)],     d_hat_u' = k4 c1 s1.
    """
    c1, k4, k5 = gains.c1, gains.k4, gains.k5
    FX = model.F_X
    ut = u_r - u_rd
    s1 = c1 * ut + u_dot
    Fu_u = model.F_u(u_r) * u_r
    # d(F_u u_r)/dt = (X_u + 2 X_uu |u_r|) u_r' / (m - X_udot)
    dFu_u = (model.X_u + 2.0 * model.X_uu * abs(u_r)) * FX * u_dot
    eps2 = switching_gain(s1, gains.k2, gains.k3)
    rate = (-c1 * (Fu_u + FX * X_tau + d_hat_u) - dFu_u - ut - k5 * s1 - eps2 * sign(s1)) / FX
    d_u = u_dot - Fu_u - FX * X_tau
    dd = d_u - d_hat_u
    V = 0.5 * ut * ut + dd * dd / (2.0 * k4) + 0.5 * s1 * s1
    return LoopOutput(rate, k4 * c1 * s1, s1, V, d_u)


def pitch_law(
    theta: float, theta_e: float, theta_ed: float, q: float, q_dot: float, q_F: float,
    delta_s: float, d_hat_q: float, u_r: float, u_dot: float,
    model: NominalModel, gains: ControllerGains,
) -> LoopOutput:
    """Eqs. (48)-(51). th~ = theta_e - theta_ed, q_d = q_F - k6 th~, q~ = q - q_d,
    s2 = c2 q~ + q~' + th~ and

    delta_s' = 1/(F_M k_delta) [-c2 (F_q q + F_M M_HS + F_M k_delta delta_s + d_hat_q - q_d')
               - d(F_q q)/dt - F_M M_HS' - F_M k_delta' delta_s + q_d'' - th~'
               - q~ - k8 s2 - eps3 sgn(s2)],          d_hat_q' = k7 c2 s2.
    """
    c2, k6, k7, k8 = gains.c2, gains.k6, gains.k7, gains.k8
    FM = model.F_M
    tt = theta_e - theta_ed
    tt_dot = q - q_F  # (25), theta_ed' = 0 between samples
    q_d_dot = -k6 * tt_dot
    q_d_ddot = -k6 * q_dot  # q_F' neglected
    qt = q - (q_F - k6 * tt)
    qt_dot = q_dot - q_d_dot
    s2 = c2 * qt + qt_dot + tt
    M_HS = model.restoring_moment(theta)
    M_HS_dot = -model.z_g_weight * math.cos(theta) * q
    kd = model.fin_gain_pitch(u_r)
    kd_dot = model.M_uuds * model.fin_gain_rate_factor(u_r) * u_dot
    Fq_q = model.F_q(q) * q
    dFq_q = (model.M_q + 2.0 * model.M_qq * abs(q)) * FM * q_dot
    eps3 = switching_gain(s2, gains.k2, gains.k3)
    model_acc = Fq_q + FM * M_HS + FM * kd * delta_s
    rate = (-c2 * (model_acc + d_hat_q - q_d_dot) - dFq_q - FM * M_HS_dot
            - FM * kd_dot * delta_s + q_d_ddot - tt_dot - qt - k8 * s2
            - eps3 * sign(s2))
    rate = ieee_divide(rate, FM * kd)
    d_q = q_dot - model_acc
    dd = d_q - d_hat_q
    V = 0.5 * tt * tt + 0.5 * qt * qt + dd * dd / (2.0 * k7) + 0.5 * s2 * s2
    return LoopOutput(rate, k7 * c2 * s2, s2, V, d_q)


def yaw_law(
    theta: float, q: float, psi_e: float, psi_ed: float, r: float, r_dot: float,
    q_dot: float, theta_F: float, q_F: float, r_F: float, delta_r: float, d_hat_r: float,
    u_r: float, u_dot: float, model: NominalModel, gains: ControllerGains,
) -> LoopOutput:
    """Eqs. (52)-(55). ps~ = psi_e - psi_ed,
    r_d = (q_F psi_e tan(theta_F) + r_F - k9 ps~) cos(theta) / cos(theta_F),
    k_r = ps~ cos(theta_F) / cos(theta), r~ = r - r_d, s3 = c3 r~ + r~' + k_r and

    delta_r' = 1/(F_N k_delta) [-c3 (F_r r + F_N k_delta delta_r + d_hat_r - r_d')
               - d(F_r r)/dt - F_N k_delta' delta_r + r_d'' - k_r' - r~
               - k11 s3 - eps4 sgn(s3)],              d_hat_r' = k10 c3 s3.

    r_d' and r_d'' are differentiated in closed form through theta (theta' = q, theta''
    = q') and psi_e (eq. 25), with theta_F, q_F, r_F and psi_ed held.
    """
    c3, k9, k10, k11 = gains.c3, gains.k9, gains.k10, gains.k11
    FN = model.F_N
    a = q_F * math.tan(theta_F)
    b = math.cos(theta_F)
    ct, st = math.cos(theta), math.sin(theta)
    pt = psi_e - psi_ed
    psi_e_dot = -a * psi_e + b * r / ct - r_F  # (25)
    psi_e_ddot = -a * psi_e_dot + b * (r_dot * ct + r * st * q) / (ct * ct)
    g = a * psi_e + r_F - k9 * pt
    g_dot = (a - k9) * psi_e_dot
    g_ddot = (a - k9) * psi_e_ddot
    r_d = g * ct / b
    r_d_dot = (g_dot * ct - g * st * q) / b
    r_d_ddot = (g_ddot * ct - 2.0 * g_dot * st * q - g * ct * q * q - g * st * q_dot) / b
    k_r = pt * b / ct
    k_r_dot = b * (psi_e_dot * ct + pt * st * q) / (ct * ct)
    rt = r - r_d
    rt_dot = r_dot - r_d_dot
    s3 = c3 * rt + rt_dot + k_r
    kd = model.fin_gain_yaw(u_r)
    kd_dot = model.N_uudr * model.fin_gain_rate_factor(u_r) * u_dot
    Fr_r = model.F_r(r) * r
    dFr_r = (model.N_r + 2.0 * model.N_rr * abs(r)) * FN * r_dot
    eps4 = switching_gain(s3, gains.k2, gains.k3)
    model_acc = Fr_r + FN * kd * delta_r
    rate = (-c3 * (model_acc + d_hat_r - r_d_dot) - dFr_r - FN * kd_dot * delta_r
            + r_d_ddot - k_r_dot - rt - k11 * s3 - eps4 * sign(s3))
    rate = ieee_divide(rate, FN * kd)
    d_r = r_dot - model_acc
    dd = d_r - d_hat_r
    V = 0.5 * pt * pt + 0.5 * rt * rt + dd * dd / (2.0 * k10) + 0.5 * s3 * s3
    return LoopOutput(rate, k10 * c3 * s3, s3, V, d_r)


def ieee_divide(num: float, den: float) -> float:
    """num / den with IEEE 754 semantics (+-inf or NaN for den = 0), as the C core
    computes it. The fin laws divide by F_M k_delta and F_N k_delta (k_delta = M_uuds
    u_r^2, floored at MIN_FIN_SPEED; the settings refuse |M_uuds| < 1e-6); should the
    product still round to zero, the run leaves the envelope (auvlab.model.envelope) on
    both engines instead of raising ZeroDivisionError here."""
    if den != 0.0:
        return num / den
    if num == 0.0 or math.isnan(num):
        return math.nan
    return math.copysign(math.inf, num) * math.copysign(1.0, den)


def saturated_rate(value: float, rate: float, low: float, high: float) -> float:
    """Anti-windup of an integrated actuator state: at a limit, a rate that pushes further
    out is zeroed (the state is held at the limit until the law turns back)."""
    if (value >= high and rate > 0.0) or (value <= low and rate < 0.0):
        return 0.0
    return rate
