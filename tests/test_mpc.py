"""LTV-MPC guidance (31)-(43): model, prediction, weights, bounds, back ends, failures."""

from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np
import pytest

import auvlab.model.guidance.mpc as mpc
from auvlab.errors import ParameterError, SolverError
from auvlab.model.guidance.mpc import (
    MPCGuidance,
    build_qp,
    coupling_gains,
    model_matrices,
    move_bounds,
    prediction_matrices,
    qp_matrices,
    stacked_weights,
    unconstrained_feedback_gain,
    unconstrained_solution,
    weight_matrices,
)
from auvlab.model.guidance.qp import CvxpyBoxQP
from auvlab.settings.scenario import MPCSettings

PI12 = math.pi / 12


# --------------------------------------------------------------------------------------
# Model (32)-(34)
# --------------------------------------------------------------------------------------
def test_coupling_gains_switch_at_pi_over_12():
    th = 0.4  # > pi/12 = 0.2618
    # psi inside the switch: k_y = cos(theta); outside: sin(psi)/psi cos(theta)
    assert coupling_gains(th, 0.0) == (math.cos(th), math.sin(th) / th)
    assert coupling_gains(th, PI12)[0] == math.cos(th)
    assert coupling_gains(th, -PI12)[0] == math.cos(th)
    psi = PI12 + 1e-9
    assert coupling_gains(th, psi)[0] == pytest.approx(math.sin(psi) / psi * math.cos(th),
                                                       rel=1e-15)
    assert coupling_gains(th, -1.3)[0] == pytest.approx(math.sin(1.3) / 1.3 * math.cos(th))
    # k_z = 1 inside, sin(theta)/theta outside
    assert coupling_gains(0.0, 1.0)[1] == 1.0
    assert coupling_gains(PI12, 1.0)[1] == 1.0
    assert coupling_gains(-0.2, 1.0)[1] == 1.0
    assert coupling_gains(-0.7, 1.0)[1] == pytest.approx(math.sin(0.7) / 0.7)
    assert coupling_gains(-0.7, 1.0)[0] == pytest.approx(math.cos(0.7) * math.sin(1) / 1)
    # the paper's switch leaves a jump of 1 - sinc(pi/12)
    jump = 1.0 - coupling_gains(PI12 + 1e-12, 0.0)[1]
    assert jump == pytest.approx(1.0 - math.sin(PI12) / PI12, abs=1e-9)


def test_model_matrices_entries():
    T, u, T1, T2 = 0.1, 1.2, 0.8, 1.5
    th, ps = 0.5, -0.9
    A, B = model_matrices(th, ps, u, T, T1, T2)
    k_y = math.sin(ps) / ps * math.cos(th)
    k_z = math.sin(th) / th
    A_ref = np.array([[1, 0, 0, T * u * k_y], [0, 1, -T * u * k_z, 0],
                      [0, 0, 1 - T / T1, 0], [0, 0, 0, 1 - T / T2]])
    B_ref = np.array([[0, 0], [0, 0], [T / T1, 0], [0, T / T2]])
    assert np.allclose(A, A_ref, rtol=0, atol=1e-15)
    assert np.array_equal(B, B_ref)


def test_model_is_euler_step_of_32():
    # one Euler step of the nonlinear (32) without disturbances equals A x + B u
    th, ps, u_rd, T = 0.6, 0.8, 1.0, 0.1
    x = np.array([2.0, -1.0, th, ps])
    uu = np.array([0.1, -0.3])
    A, B = model_matrices(th, ps, u_rd, T, 1.0, 1.0)
    f = np.array([u_rd * math.sin(ps) * math.cos(th), -u_rd * math.sin(th),
                  uu[0] - th, uu[1] - ps])
    assert np.allclose(A @ x + B @ uu, x + T * f, atol=1e-15)


# --------------------------------------------------------------------------------------
# Prediction (35)
# --------------------------------------------------------------------------------------
def rollout(A, B, x0, moves, Np, hold):
    """x_{k+1} = A x_k + B u_k with u = moves[j] for j < Nc, then 0 (or the last move)."""
    Nc = len(moves)
    xs, x = [], np.array(x0, dtype=float)
    for i in range(Np):
        held = moves[-1] if hold else np.zeros(B.shape[1])
        u = moves[i] if i < Nc else held
        x = A @ x + B @ u
        xs.append(x)
    return np.concatenate(xs)


@pytest.mark.parametrize("hold", [False, True])
def test_prediction_matrices_match_rollout(hold):
    rng = np.random.default_rng(4)
    cases = [(6, 3), (6, 6), (6, 1), (10, 4), (1, 1)]
    for Np, Nc in cases:
        for trial in range(10):
            if trial % 2:
                A, B = model_matrices(rng.uniform(-1, 1), rng.uniform(-2, 2), 1.0, 0.1,
                                      rng.uniform(0.3, 3), rng.uniform(0.3, 3))
            else:  # a dense random system too
                A = rng.normal(size=(3, 3)) * 0.5
                B = rng.normal(size=(3, 2))
            x0 = rng.normal(size=A.shape[0])
            moves = [rng.normal(size=B.shape[1]) for _ in range(Nc)]
            Psi, Theta = prediction_matrices(A, B, Np, Nc, hold_last_move=hold)
            Y = Psi @ x0 + Theta @ np.concatenate(moves)
            assert np.allclose(Y, rollout(A, B, x0, moves, Np, hold), atol=1e-12)


def test_paper_theta_last_row_and_zero_blocks():
    A, B = model_matrices(0.5, 0.5, 1.0, 0.1, 1.0, 1.0)
    Np, Nc = 6, 3
    _, Theta = prediction_matrices(A, B, Np, Nc)
    blk = lambda i, j: Theta[(i - 1) * 4:i * 4, j * 2:(j + 1) * 2]  # noqa: E731
    mp = np.linalg.matrix_power
    assert np.allclose(blk(Np, Nc - 1), mp(A, Np - Nc) @ B)  # ends in A^{Np-Nc} B
    assert np.allclose(blk(Np, 0), mp(A, Np - 1) @ B)
    assert np.array_equal(blk(1, 1), np.zeros((4, 2)))
    assert np.array_equal(blk(2, 2), np.zeros((4, 2)))
    _, Theta_h = prediction_matrices(A, B, Np, Nc, hold_last_move=True)
    assert np.allclose(Theta_h[:, :4], Theta[:, :4])  # only the last column differs
    assert not np.allclose(Theta_h[:, 4:], Theta[:, 4:])


# --------------------------------------------------------------------------------------
# Weights (42) and bounds (36)-(40)
# --------------------------------------------------------------------------------------
def test_boundary_layer_weights():
    s = MPCSettings(Delta_L=0.5, Q_max=1.0, Q_min=0.02, Q33=2.0, Q44=3.0, R11=4.0, R22=5.0)
    Q, R = weight_matrices(s, 0.5, -0.49)  # |y_e| >= Delta_L -> Q_max, |z_e| < -> Q_min
    assert np.array_equal(np.diag(Q), [1.0, 0.02, 2.0, 3.0])
    assert np.array_equal(R, np.diag([4.0, 5.0]))
    Q, _ = weight_matrices(s, -0.1, 7.0)
    assert np.array_equal(np.diag(Q), [0.02, 1.0, 2.0, 3.0])
    Q, _ = weight_matrices(MPCSettings(Delta_L=0.0), 0.0, 0.0)  # paper's default: Q_max
    assert np.array_equal(np.diag(Q)[:2], [1.0, 1.0])
    Qbar, Rbar = stacked_weights(Q, R, 6, 3)
    assert Qbar.shape == (24, 24) and Rbar.shape == (6, 6)
    assert np.array_equal(np.diag(Qbar), np.tile(np.diag(Q), 6))


@pytest.mark.parametrize(
    ("y_e", "z_e", "first"),
    [
        # first move (theta lo, theta hi, psi lo, psi hi)
        (1.0, 1.0, (0.0, math.pi / 4, -math.pi / 2, 0.0)),  # z>0: theta>=0; y>0: psi<=0
        (-1.0, -1.0, (-math.pi / 4, 0.0, 0.0, math.pi / 2)),
        (0.0, 0.0, (-math.pi / 4, math.pi / 4, -math.pi / 2, math.pi / 2)),  # sgn(0) = 0
    ],
)
def test_move_bounds(y_e, z_e, first):
    s = MPCSettings()
    lo, hi = move_bounds(s, y_e, z_e)
    assert (lo[0], hi[0], lo[1], hi[1]) == first
    assert np.array_equal(lo[2:], np.tile([-math.pi / 4, -math.pi / 2], 2))
    assert np.array_equal(hi[2:], np.tile([math.pi / 4, math.pi / 2], 2))
    lo, hi = move_bounds(MPCSettings(stability_constraints=False), y_e, z_e)
    assert lo[0] == -math.pi / 4 and hi[1] == math.pi / 2


def test_stability_bounds_make_k_nonpositive():
    rng = np.random.default_rng(0)
    g = MPCGuidance(MPCSettings(), 1.0, 0.1)
    for _ in range(200):
        c = g.command(*rng.normal(size=2) * 5, rng.uniform(-1, 1), rng.uniform(-2, 2))
        assert c.k_theta <= 0.0 and c.k_psi <= 0.0


# --------------------------------------------------------------------------------------
# QP (43): construction and the back ends
# --------------------------------------------------------------------------------------
def stacked_least_squares(s, u_rd, T, x):
    """Unconstrained minimiser of (41) as an explicit least-squares problem: stack
    sqrt(Qbar)(Psi x + Theta U) and sqrt(Rbar) U (no E, F)."""
    A, B = model_matrices(x[2], x[3], u_rd, T, s.T1, s.T2)
    Psi, Theta = prediction_matrices(A, B, s.Np, s.Nc, s.hold_last_move)
    Q, R = weight_matrices(s, x[0], x[1])
    Qbar, Rbar = stacked_weights(Q, R, s.Np, s.Nc)
    M = np.vstack([np.sqrt(Qbar) @ Theta, np.sqrt(Rbar)])
    b = -np.concatenate([np.sqrt(Qbar) @ Psi @ x, np.zeros(2 * s.Nc)])
    return np.linalg.lstsq(M, b, rcond=None)[0]


def test_cost_41_equals_qp_form_plus_constant():
    s = MPCSettings(Delta_L=0.5)
    rng = np.random.default_rng(1)
    x = np.array([0.3, -2.0, 0.4, -0.7])
    A, B = model_matrices(x[2], x[3], 1.0, 0.1, s.T1, s.T2)
    Psi, Theta = prediction_matrices(A, B, s.Np, s.Nc)
    Q, R = weight_matrices(s, x[0], x[1])
    Qbar, Rbar = stacked_weights(Q, R, s.Np, s.Nc)
    E, F = qp_matrices(Psi, Theta, Qbar, Rbar, x)
    for _ in range(5):
        U = rng.normal(size=6)
        Y = Psi @ x + Theta @ U
        cost_41 = Y @ Qbar @ Y + U @ Rbar @ U
        cost_43 = (Psi @ x) @ Qbar @ (Psi @ x) + U @ E @ U + 2 * U @ F
        assert abs(cost_41 - cost_43) <= 1e-12 * abs(cost_41)


@pytest.mark.parametrize("hold", [False, True])
def test_qp_splits_into_two_channels_with_the_same_minimiser(hold):
    """E of (43) has no theta/psi cross terms (A_k couples z_e only to theta_e, y_e only to
    psi_e; Q, R diagonal), so the minimiser of the whole QP is the two channels' minimisers
    side by side; each channel solved here independently by scipy's BVLS. (This is the
    split the C core makes.)"""
    from scipy.optimize import lsq_linear

    rng = np.random.default_rng(6)
    for Np, Nc in [(6, 3), (5, 5), (8, 1), (1, 1)]:
        s = MPCSettings(Np=Np, Nc=Nc, Delta_L=1.0, T1=0.7, T2=1.9, Q33=0.5, Q44=3.0,
                        R11=0.3, R22=2.0, hold_last_move=hold)
        g = MPCGuidance(s, 1.4, 0.2)
        for _ in range(10):
            x = [rng.normal() * 2, rng.normal() * 2, rng.uniform(-1.2, 1.2),
                 rng.uniform(-3, 3)]
            ref = build_qp(s, 1.4, 0.2, *x)
            assert np.array_equal(ref.E[0::2, 1::2], np.zeros((Nc, Nc)))
            U = np.empty(2 * Nc)
            for ch in (slice(0, None, 2), slice(1, None, 2)):
                E, F = ref.E[ch, ch], ref.F[ch]
                L = np.linalg.cholesky(E)  # x'Ex + 2F'x = ||L'x + L^-1 F||^2 + const
                U[ch] = lsq_linear(L.T, -np.linalg.solve(L, F), bounds=(ref.lo[ch],
                                   ref.hi[ch]), method="bvls", tol=1e-14, lsmr_tol=None).x
            got, status, _ = g.solve(*x)
            assert status == "optimal"
            assert np.max(np.abs(np.subtract(got, U))) < 1e-9


def test_back_ends_agree_on_500_random_states_with_active_bounds():
    rng = np.random.default_rng(2024)
    pairs = {}
    worst = 0.0
    box_active = stab_active = 0
    n = 500
    for _ in range(n):
        delta = float(rng.choice([0.0, 0.5, 2.0]))
        if delta not in pairs:
            pairs[delta] = (MPCGuidance(MPCSettings(Delta_L=delta), 1.0, 0.1),
                            MPCGuidance(MPCSettings(Delta_L=delta, backend="cvxpy"), 1.0, 0.1))
        fast, ref = pairs[delta]
        x = [rng.normal() * 10, rng.normal() * 10, rng.uniform(-1.2, 1.2),
             rng.uniform(-2.5, 2.5)]
        Uf, sf, _ = fast.solve(*x)
        Uc, sc, _ = ref.solve(*x)
        assert sf == "optimal" and sc == "optimal"
        worst = max(worst, float(np.max(np.abs(np.subtract(Uf, Uc)))))
        s = fast.settings
        Uf = np.array(Uf)
        if (np.any(np.abs(Uf[0::2]) == s.theta_ed_max)
                or np.any(np.abs(Uf[1::2]) == s.psi_ed_max)):
            box_active += 1
        # stability bound active: first move pinned at 0 although the error is non-zero
        # and the unconstrained optimum has the forbidden sign
        qp = build_qp(s, 1.0, 0.1, *x)
        u0 = unconstrained_solution(qp.E, qp.F)
        if (Uf[0] == 0.0 and x[1] * u0[0] < 0) or (Uf[1] == 0.0 and x[0] * u0[1] > 0):
            stab_active += 1
        # the command of the guidance object is the first move
        cf, cc = fast.command(*x), ref.command(*x)
        assert abs(cf.theta_ed - cc.theta_ed) < 1e-7 and abs(cf.psi_ed - cc.psi_ed) < 1e-7
    assert worst < 1e-7
    assert box_active > 0.2 * n
    assert stab_active > 0.1 * n


def test_unconstrained_mpc_is_minus_E_inverse_F():
    s = MPCSettings(theta_ed_max=math.pi / 2 - 1e-3, psi_ed_max=math.pi - 1e-3,
                    stability_constraints=False, Delta_L=0.3)
    rng = np.random.default_rng(9)
    for hold in (False, True):
        s2 = dataclasses.replace(s, hold_last_move=hold)
        g = MPCGuidance(s2, 1.0, 0.1)
        for _ in range(50):
            x = np.array([rng.normal() * 0.5, rng.normal() * 0.5, rng.uniform(-0.5, 0.5),
                          rng.uniform(-0.5, 0.5)])
            qp = build_qp(s2, 1.0, 0.1, *x)
            U = np.array(g.solve(*x)[0])
            u_star = unconstrained_solution(qp.E, qp.F)
            assert np.max(np.abs(u_star)) < 1.0  # bounds really are far away
            assert np.allclose(U, u_star, atol=1e-12)
            assert np.allclose(U, stacked_least_squares(s2, 1.0, 0.1, x), atol=1e-10)


def test_unconstrained_feedback_gain():
    s = MPCSettings()
    th, ps = 0.4, -0.6
    K = unconstrained_feedback_gain(s, 1.0, 0.1, th, ps)
    assert K.shape == (2, 4)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = rng.normal(size=4)
        x[2], x[3] = th, ps  # same linearisation point as K
        qp = build_qp(s, 1.0, 0.1, *x)
        assert np.allclose(-K @ x, unconstrained_solution(qp.E, qp.F)[:2], atol=1e-12)
    # structure: theta_ed depends only on (z_e, theta_e), psi_ed only on (y_e, psi_e)
    assert K[0, 0] == 0.0 and K[0, 3] == 0.0 and K[1, 1] == 0.0 and K[1, 2] == 0.0
    # the unconstrained receding-horizon law is stable about the origin
    A, B = model_matrices(0.0, 0.0, 1.0, 0.1, s.T1, s.T2)
    K0 = unconstrained_feedback_gain(s, 1.0, 0.1)
    assert np.max(np.abs(np.linalg.eigvals(A - B @ K0))) < 1.0


# --------------------------------------------------------------------------------------
# Guidance object: records, failures, inputs
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ["daqp", "cvxpy"])
def test_command_records_time_status_iterations(backend):
    g = MPCGuidance(MPCSettings(backend=backend), 1.0, 0.1, keep_history=True)
    c = g.command(3.0, -1.0, 0.2, 0.5)
    assert c.status == "optimal" and c.iterations >= 1 and c.solve_time > 0
    assert g.history == [c] and g.failures == 0
    assert (c.k_theta, c.k_psi) == (c.theta_ed * 1.0, c.psi_ed * 1.0)  # -sgn(-1), sgn(3)
    assert g.last_solution[:2] == (c.theta_ed, c.psi_ed)
    g.reset()
    assert g.history == [] and g.last_solution is None
    quiet = MPCGuidance(MPCSettings(backend=backend), 1.0, 0.1)
    quiet.command(3.0, -1.0, 0.2, 0.5)
    assert quiet.history == []


def test_failure_mid_run_holds_previous_command(monkeypatch, caplog):
    g = MPCGuidance(MPCSettings(), 1.0, 0.1)
    first = g.command(2.0, 1.0, 0.1, 0.1)
    assert first.status == "optimal" and first.theta_ed != 0.0 and first.psi_ed != 0.0

    def boom(*args, **kwargs):
        raise SolverError("injected")

    monkeypatch.setattr(mpc, "solve_box_qp", boom)
    with caplog.at_level(logging.WARNING, logger="auvlab.model.guidance.mpc"):
        c = g.command(-5.0, 3.0, -0.2, 0.4)
    assert c.status == "failed"
    assert (c.theta_ed, c.psi_ed) == (first.theta_ed, first.psi_ed)
    assert g.failures == 1
    assert any(r.name == "auvlab.model.guidance.mpc" and r.levelno == logging.WARNING
               and "injected" in r.getMessage() for r in caplog.records)
    assert all(math.isfinite(v) for v in (c.theta_ed, c.psi_ed, c.k_theta, c.k_psi))

    # a solver that "succeeds" with NaN is a failure too
    from auvlab.model.guidance.qp import QPResult

    monkeypatch.setattr(mpc, "solve_box_qp",
                        lambda E, F, lo, hi: QPResult((math.nan,) * len(F), "optimal", 1, 0.0))
    c = g.command(1.0, 1.0, 0.0, 0.0)
    assert c.status == "failed" and g.failures == 2 and c.theta_ed == first.theta_ed
    monkeypatch.undo()
    c = g.command(1.0, 1.0, 0.0, 0.0)  # recovers
    assert c.status == "optimal" and g.failures == 2


def test_failure_before_first_success_gives_zero(monkeypatch, caplog):
    g = MPCGuidance(MPCSettings(backend="cvxpy"), 1.0, 0.1)
    from auvlab.model.guidance.qp import QPResult

    monkeypatch.setattr(CvxpyBoxQP, "solve",
                        lambda self, E, F, lo, hi: QPResult((0.1,) * 6, "infeasible", 3, 0.0))
    with caplog.at_level(logging.WARNING, logger="auvlab.model.guidance.mpc"):
        c = g.command(1.0, 1.0, 0.0, 0.0)
    assert (c.theta_ed, c.psi_ed, c.status) == (0.0, 0.0, "failed")
    assert g.failures == 1 and "infeasible" in caplog.text


def test_non_finite_state_is_a_failure_not_a_nan():
    g = MPCGuidance(MPCSettings(), 1.0, 0.1)
    c0 = g.command(1.0, 1.0, 0.0, 0.0)
    c = g.command(math.nan, 1.0, 0.0, 0.0)
    assert c.status == "failed" and c.is_finite() and c.theta_ed == c0.theta_ed
    assert math.isfinite(c.k_theta) and math.isfinite(c.k_psi)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"u_rd": 0.0}, "u_rd"), ({"u_rd": -1.0}, "u_rd"), ({"u_rd": math.inf}, "u_rd"),
     ({"T": 0.0}, "T"), ({"T": -0.1}, "T"), ({"T": math.nan}, "T")],
)
def test_bad_guidance_arguments_raise(kwargs, field):
    args = {"u_rd": 1.0, "T": 0.1, **kwargs}
    with pytest.raises(ParameterError) as info:
        MPCGuidance(MPCSettings(), args["u_rd"], args["T"])
    assert info.value.field == field and field in str(info.value)


def test_bad_settings_raise():
    with pytest.raises(ParameterError) as info:
        MPCSettings(Nc=7, Np=6)
    assert info.value.field == "guidance.mpc.Nc"
    with pytest.raises(ParameterError) as info:
        prediction_matrices(np.eye(4), np.zeros((4, 2)), 3, 4)
    assert info.value.field == "Nc"
    with pytest.raises(ParameterError) as info:
        MPCGuidance("not settings", 1.0, 0.1)  # type: ignore[arg-type]
    assert info.value.field == "settings"


def test_back_ends_agree_on_near_converged_states_where_bounds_are_barely_active():
    """Near the path, F is tiny and the stability bounds (40) sit at the unconstrained
    optimum: an interior-point answer must be polished onto the right vertex."""
    rng = np.random.default_rng(11)
    fast = MPCGuidance(MPCSettings(Delta_L=0.5), 1.0, 0.1)
    ref = MPCGuidance(MPCSettings(Delta_L=0.5, backend="cvxpy"), 1.0, 0.1)
    worst = 0.0
    for _ in range(300):
        y_e, z_e = rng.normal(0, 0.5, 2)
        theta_e, psi_e = rng.normal(0, 0.01, 2)
        a = fast.command(y_e, z_e, theta_e, psi_e)
        b = ref.command(y_e, z_e, theta_e, psi_e)
        assert a.status == b.status == "optimal"
        worst = max(worst, abs(a.theta_ed - b.theta_ed), abs(a.psi_ed - b.psi_ed))
    assert worst < 1e-9
