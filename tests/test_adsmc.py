"""ADSMC (44)-(55): along a run on the exact model (18), each loop's V-dot is <= 0 and equals
the closed form printed under its law.

The exact model is the nominal plant (d = 0), the path a straight level line (q_F = r_F = 0)
and the guidance command held between samples, which are the conditions of the paper's
derivations. V-dot is taken numerically, as the directional derivative of V along the
state derivative, and compared with -c1 u~^2 - k5 s1^2 - eps2 |s1| (surge),
-k6 th~^2 - c2 q~^2 - k8 s2^2 - eps3 |s2| (pitch), -k9 ps~^2 - c3 r~^2 - k11 s3^2 - eps4 |s3|
(yaw), with u~, th~, q~, ps~, r~ rebuilt here from the paper's definitions.
"""

import math

import numpy as np
import pytest

from auvlab.model.control.adsmc import saturated_rate
from auvlab.model.loop import I_DR, I_DS, ClosedLoop
from auvlab.settings.scenario import Scenario


def _eps(s, g):
    return g.k2 * (1 - math.exp(-g.k3 * abs(s)))


@pytest.fixture(scope="module")
def exact_run():
    sc = Scenario().with_changes(
        plant={"model": "nominal"}, guidance={"law": "los", "los": {"lookahead": 10.0}},
        path={"waypoints": ((0.0, 0.0, 5.0), (100.0, 0.0, 5.0), (200.0, 0.0, 5.0))},
        initial={"xi": 5.0, "eta": 3.0, "zeta": 4.0, "psi": 0.3, "surge": 0.8},
        run={"duration": 60.0})
    loop = ClosedLoop(sc)
    x = loop.initial_state()
    T, n_sub = sc.run.guidance_period, 20
    dt = T / n_sub
    samples = []
    for k in range(int(sc.run.duration / T)):
        cmd = loop.guidance_step(x)
        for j in range(n_sub):
            t = k * T + j * dt
            samples.append((t, list(x), cmd.theta_ed, cmd.psi_ed))
            x = loop.rk4_step(t, x, dt, cmd.theta_ed, cmd.psi_ed)
    return loop, samples


def _vdot_numeric(loop, t, x, th_ed, ps_ed, name, h=1e-6):
    f = loop.derivative(t, x, th_ed, ps_ed)
    plus, minus = {}, {}
    loop.derivative(t, [a + h * b for a, b in zip(x, f, strict=True)], th_ed, ps_ed, plus)
    loop.derivative(t, [a - h * b for a, b in zip(x, f, strict=True)], th_ed, ps_ed, minus)
    return (plus[name] - minus[name]) / (2 * h)


def _unsaturated(loop, t, x, th_ed, ps_ed):
    lim = loop.fin_limit
    return abs(x[I_DS]) < lim - 1e-6 and abs(x[I_DR]) < lim - 1e-6


def test_every_loop_has_nonpositive_vdot_equal_to_the_closed_form(exact_run):
    loop, samples = exact_run
    g = loop.scenario.gains
    u_rd = loop.scenario.run.u_rd
    checked = 0
    for t, x, th_ed, ps_ed in samples[5::37]:
        if not _unsaturated(loop, t, x, th_ed, ps_ed):
            continue
        rec = {}
        loop.derivative(t, x, th_ed, ps_ed, rec)
        theta, q, r = x[3], x[8], x[9]
        # surge (45)-(46)
        ut = x[5] - u_rd
        vdot_u = -g.c1 * ut**2 - g.k5 * rec["s1"] ** 2 - _eps(rec["s1"], g) * abs(rec["s1"])
        # pitch (48)-(51): q_F = 0 on a level line
        tt = rec["theta_e"] - th_ed
        qt = q - (0.0 - g.k6 * tt)
        vdot_q = (-g.k6 * tt**2 - g.c2 * qt**2 - g.k8 * rec["s2"] ** 2
                  - _eps(rec["s2"], g) * abs(rec["s2"]))
        # yaw (52)-(55): theta_F = q_F = r_F = 0
        pt = rec["psi_e"] - ps_ed
        rt = r - (-g.k9 * pt) * math.cos(theta)
        vdot_r = (-g.k9 * pt**2 - g.c3 * rt**2 - g.k11 * rec["s3"] ** 2
                  - _eps(rec["s3"], g) * abs(rec["s3"]))
        # the sliding variables (44), (49), (53) rebuilt from their definitions and the
        # plant's accelerations, not taken from the controller
        u_dot, _, _, q_dot, r_dot = loop.plant.accelerations(
            *x[5:10], theta, x[12], x[13], x[14])
        assert rec["s1"] == pytest.approx(g.c1 * ut + u_dot, rel=1e-9, abs=1e-12)
        qt_dot = q_dot - (-g.k6 * q)  # q_d' = -k6 th~' = -k6 (q - q_F), q_F = 0
        assert rec["s2"] == pytest.approx(g.c2 * qt + qt_dot + tt, rel=1e-9, abs=1e-12)
        pt_dot = r / math.cos(theta)  # (25) with theta_F = q_F = r_F = 0
        r_d_dot = -g.k9 * pt_dot * math.cos(theta) + g.k9 * pt * math.sin(theta) * q
        k_r = pt / math.cos(theta)
        assert rec["s3"] == pytest.approx(g.c3 * rt + (r_dot - r_d_dot) + k_r, rel=1e-9,
                                          abs=1e-12)
        for name, expected in (("V_surge", vdot_u), ("V_pitch", vdot_q), ("V_yaw", vdot_r)):
            numeric = _vdot_numeric(loop, t, x, th_ed, ps_ed, name)
            assert expected <= 0.0
            assert numeric == pytest.approx(expected, rel=1e-4, abs=1e-9), (name, t)
        checked += 1
    assert checked > 100


def test_lyapunov_functions_decrease_between_guidance_samples(exact_run):
    loop, samples = exact_run
    for name in ("V_surge", "V_pitch", "V_yaw"):
        worst_rise = 0.0
        for (t0, x0, th0, ps0), (t1, x1, th1, ps1) in zip(samples, samples[1:], strict=False):
            if (th0, ps0) != (th1, ps1) or not _unsaturated(loop, t0, x0, th0, ps0):
                continue  # the command steps at a sample: V jumps there by design
            a, b = {}, {}
            loop.derivative(t0, x0, th0, ps0, a)
            loop.derivative(t1, x1, th1, ps1, b)
            worst_rise = max(worst_rise, b[name] - a[name])
        assert worst_rise < 1e-9, name


def test_the_run_converges_on_the_exact_model(exact_run):
    loop, samples = exact_run
    t, x, th, ps = samples[-1]
    rec = {}
    loop.derivative(t, x, th, ps, rec)
    assert abs(rec["y_e"]) < 0.05 and abs(rec["z_e"]) < 0.05
    assert abs(rec["u_r"] - 1.0) < 1e-3
    assert np.isclose(rec["v_r"], 0.0) and np.isclose(rec["w_r"], 0.0)  # (18) has no coupling


def test_anti_windup_holds_a_saturated_actuator():
    assert saturated_rate(0.35, 1.0, -0.35, 0.35) == 0.0
    assert saturated_rate(0.35, -1.0, -0.35, 0.35) == -1.0
    assert saturated_rate(-0.35, -2.0, -0.35, 0.35) == 0.0
    assert saturated_rate(0.1, 3.0, -0.35, 0.35) == 3.0
