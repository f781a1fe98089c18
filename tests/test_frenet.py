"""Serret-Frenet errors (20) against a direct geometric construction."""

import math

import numpy as np
import pytest

from auvlab.model.frenet import frame_rates, frenet_errors, inertial_to_frenet, wrap_angle
from auvlab.model.path import NaturalCubicSpline
from auvlab.model.vehicle import body_to_inertial

RNG = np.random.default_rng(3)
PATH3D = NaturalCubicSpline([(0, 0, 5), (20, 10, 8), (40, -5, 3), (60, 5, 6), (80, 0, 10)])


def test_R1_is_J1_transposed_at_the_path_angles():
    for th, ps in RNG.uniform([-1.2, -3], [1.2, 3], size=(10, 2)):
        assert np.allclose(np.array(inertial_to_frenet(th, ps)),
                           np.array(body_to_inertial(th, ps)).T, atol=1e-15)


@pytest.mark.parametrize("sigma", [0.3, 1.0, 1.7, 2.5, 3.9])
def test_position_errors_are_projections_on_the_geometric_frame(sigma):
    # tangent by central differences of the position; normal horizontal, to starboard
    h = 1e-6
    p = PATH3D.position(sigma)
    t = (PATH3D.position(sigma + h) - PATH3D.position(sigma - h))
    t /= np.linalg.norm(t)
    n = np.cross([0.0, 0.0, 1.0], t)
    n /= np.linalg.norm(n)
    b = np.cross(t, n)
    for _ in range(5):
        vehicle = p + RNG.normal(0, 3, 3)
        theta, psi = RNG.uniform(-0.5, 0.5), RNG.uniform(-3, 3)
        e = frenet_errors(tuple(vehicle), theta, psi, PATH3D.point(sigma))
        d = vehicle - p
        assert e.x_e == pytest.approx(d @ t, abs=1e-6)
        assert e.y_e == pytest.approx(d @ n, abs=1e-6)
        assert e.z_e == pytest.approx(d @ b, abs=1e-6)
        theta_F = math.atan2(-t[2], math.hypot(t[0], t[1]))
        psi_F = math.atan2(t[1], t[0])
        assert e.theta_e == pytest.approx(theta - theta_F, abs=1e-6)
        dpsi = math.atan2(math.sin(psi - psi_F), math.cos(psi - psi_F))
        assert e.psi_e == pytest.approx(math.cos(theta_F) * dpsi, abs=1e-6)


def test_sign_conventions_deeper_is_positive_z_e_and_starboard_is_positive_y_e():
    flat = NaturalCubicSpline([(0, 0, 5), (10, 0, 5), (20, 0, 5)])  # heading +xi
    e = frenet_errors((10.0, 2.0, 6.0), 0.0, 0.0, flat.point(1.0))
    assert e.y_e == pytest.approx(2.0) and e.z_e == pytest.approx(1.0)
    assert e.x_e == pytest.approx(0.0, abs=1e-12)


def test_wrap_angle_matches_atan2_and_maps_pi_to_pi():
    for a in RNG.uniform(-20, 20, 200):
        assert wrap_angle(a) == pytest.approx(math.atan2(math.sin(a), math.cos(a)), abs=1e-12)
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)


@pytest.mark.parametrize("sigma", [0.4, 1.5, 3.2])
def test_frame_rates_are_time_derivatives_of_the_path_angles(sigma):
    sigma_dot, h = 0.07, 1e-6
    q_F, r_F = frame_rates(PATH3D.point(sigma), sigma_dot)
    a, b = PATH3D.point(sigma - h), PATH3D.point(sigma + h)
    assert q_F == pytest.approx((b.theta_F - a.theta_F) / (2 * h) * sigma_dot, rel=1e-5)
    psi_rate = (b.psi_F - a.psi_F) / (2 * h) * sigma_dot
    assert r_F == pytest.approx(math.cos(PATH3D.point(sigma).theta_F) * psi_rate, rel=1e-5)
