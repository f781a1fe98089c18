"""Virtual target: observer (26) convergence in closed form, speed law (29), LOS law."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvlab.model.guidance.los import LOSGuidance
from auvlab.model.virtual_target import (
    initial_observer_state,
    observer_estimate,
    observer_rate,
    switching_gain,
    target_speed,
)
from auvlab.settings.scenario import ControllerGains, LOSSettings


def test_observer_error_decays_as_exp_minus_kxp_t_for_a_constant_disturbance():
    """(27): with d_x constant, d~' = -k_xp d~ whatever the target does."""
    k_xp, d_x, along = 1.1, 0.23, 0.9

    def u_F(t):  # any target speed profile
        return 0.8 + 0.3 * math.sin(0.7 * t)

    def rhs(t, y):
        x_e, d_xp = y
        return [along - u_F(t) + d_x, observer_rate(d_xp, x_e, along, u_F(t), k_xp)]

    x0 = -4.0
    y0 = [x0, initial_observer_state(x0, k_xp)]
    sol = solve_ivp(rhs, (0, 6), y0, rtol=1e-11, atol=1e-12, dense_output=True)
    assert observer_estimate(y0[1], x0, k_xp) == 0.0
    for t in (0.5, 2.0, 6.0):
        x_e, d_xp = sol.sol(t)
        d_hat = observer_estimate(d_xp, x_e, k_xp)
        assert d_hat - d_x == pytest.approx((0.0 - d_x) * math.exp(-k_xp * t), abs=1e-8)


def test_target_speed_is_equation_29_and_never_reverses():
    g = ControllerGains()
    x_e, along, d_hat = 0.4, 0.95, -0.02
    eps = g.k2 * (1 - math.exp(-g.k3 * abs(x_e)))
    assert switching_gain(x_e, g.k2, g.k3) == pytest.approx(eps)
    assert target_speed(x_e, along, d_hat, g) == pytest.approx(along + g.k1 * x_e + d_hat + eps)
    # far behind the target: the law asks for a negative speed; it is clamped to 0
    assert target_speed(-10.0, 1.0, 0.0, g) == 0.0
    assert target_speed(-10.0, 1.0, 0.0, g, allow_reverse=True) == pytest.approx(
        1.0 - 6.0 - g.k2 * (1 - math.exp(-g.k3 * 10.0)))


@pytest.mark.parametrize("delta", [5.0, 15.0])
def test_los_angles_and_its_stability_values(delta):
    los = LOSGuidance(LOSSettings(lookahead=delta))
    for y_e, z_e in np.random.default_rng(1).normal(0, 10, size=(50, 2)):
        c = los.command(y_e, z_e, 0.0, 0.0)
        assert c.psi_ed == pytest.approx(max(-math.atan(y_e / delta), -math.pi / 2))
        assert c.theta_ed == pytest.approx(
            min(max(math.atan(z_e / delta), -math.pi / 4), math.pi / 4))
        assert c.k_theta <= 0 and c.k_psi <= 0  # LOS always turns toward the path
