"""Natural cubic spline (1)-(8) against scipy, and its curvature against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from auvlab.errors import ParameterError
from auvlab.model.path import (
    NaturalCubicSpline,
    curvature,
    sample_batch,
    sample_linear,
    sampling_matrices,
    solve_tangents,
    spline_coefficients,
)


def _random_points(rng, shape):
    return rng.normal(scale=20.0, size=shape)


@pytest.mark.parametrize("n_points", [2, 3, 6, 11])
def test_matches_scipy_natural_spline_on_integer_knots(n_points):
    rng = np.random.default_rng(n_points)
    pts = _random_points(rng, (n_points, 3))
    ref = CubicSpline(np.arange(n_points), pts, bc_type="natural", axis=0)
    sp = NaturalCubicSpline(pts)
    sigma = np.linspace(0.0, n_points - 1, 173)
    for order in (0, 1, 2):
        np.testing.assert_allclose(sp.derivative(sigma, order), ref(sigma, order),
                                   rtol=1e-10, atol=1e-9)
    # knot slopes D_k of (8) are scipy's first derivatives at the knots
    np.testing.assert_allclose(solve_tangents(pts), ref(np.arange(n_points), 1), atol=1e-9)


def test_batch_shapes_match_scipy():
    rng = np.random.default_rng(1)
    pts = _random_points(rng, (2, 3, 6, 3))  # batch (2, 3) of 6-waypoint paths
    d_omega = 0.05
    coeffs = spline_coefficients(pts)
    assert coeffs.shape == (2, 3, 5, 4, 3)
    out = sample_batch(coeffs, d_omega)
    sigma = np.arange(0, 5 * 20 + 1) * d_omega
    for order, vals in enumerate(out):
        assert vals.shape == (2, 3, 101, 3)
        for i in range(2):
            for j in range(3):
                ref = CubicSpline(np.arange(6), pts[i, j], bc_type="natural", axis=0)
                np.testing.assert_allclose(vals[i, j], ref(sigma, order), atol=1e-9)


def test_natural_end_conditions_and_c2_continuity():
    rng = np.random.default_rng(2)
    sp = NaturalCubicSpline(_random_points(rng, (7, 3)))
    np.testing.assert_allclose(sp.derivative(0.0, 2), 0.0, atol=1e-9)
    np.testing.assert_allclose(sp.derivative(6.0, 2), 0.0, atol=1e-9)
    for k in range(1, 6):
        for order in (0, 1, 2):
            left = np.einsum("j,jd->d", np.array([1.0, 1.0, 1.0, 1.0]) if order == 0 else
                             (np.array([0.0, 1.0, 2.0, 3.0]) if order == 1 else
                              np.array([0.0, 0.0, 2.0, 6.0])), sp.coefficients[k - 1])
            np.testing.assert_allclose(left, sp.derivative(float(k), order), atol=1e-9)


def test_linear_sampling_operator_equals_direct_sampling():
    rng = np.random.default_rng(3)
    pts = _random_points(rng, (4, 5, 6, 3))
    direct = sample_batch(spline_coefficients(pts), 0.02)
    linear = sample_linear(pts, 0.02)
    for a, b in zip(direct, linear, strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-10)
    mats = sampling_matrices(5, 0.02)
    assert mats.shape == (3, 251, 6)
    assert not mats.flags.writeable
    # positions: every row is a partition of unity (a constant path stays constant)
    np.testing.assert_allclose(mats[0].sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(mats[1:].sum(axis=2), 0.0, atol=1e-12)


def test_sampling_grid_has_shared_knots_once():
    pts = np.array([[0.0, 0, 0], [1, 0, 0], [2, 1, 0], [3, 1, 0]])
    pos = sample_batch(spline_coefficients(pts), 0.25, orders=(0,))[0]
    assert pos.shape == (3 * 4 + 1, 3)
    np.testing.assert_allclose(pos[::4], pts, atol=1e-12)
    with pytest.raises(ParameterError) as exc:
        sample_batch(spline_coefficients(pts), 0.3)
    assert exc.value.field == "d_omega"


# --- curvature -------------------------------------------------------------------------
@pytest.mark.parametrize("R", [5.0, 10.0, 37.5])
def test_curvature_of_closed_form_circle(R):
    t = np.linspace(0.0, 2 * np.pi, 50)
    d1 = np.stack([-R * np.sin(t), R * np.cos(t), 0 * t], axis=-1)
    d2 = np.stack([-R * np.cos(t), -R * np.sin(t), 0 * t], axis=-1)
    np.testing.assert_allclose(curvature(d1, d2), 1.0 / R, rtol=1e-12)
    np.testing.assert_allclose(curvature(d1[:, :2], d2[:, :2]), 1.0 / R, rtol=1e-12)
    # a faster parameterisation (t -> 3t) must not change it
    np.testing.assert_allclose(curvature(3 * d1, 9 * d2), 1.0 / R, rtol=1e-12)


@pytest.mark.parametrize(("a", "c"), [(10.0, 2.0), (4.0, 3.0)])
def test_curvature_of_closed_form_helix(a, c):
    t = np.linspace(-3.0, 3.0, 41)
    d1 = np.stack([-a * np.sin(t), a * np.cos(t), c + 0 * t], axis=-1)
    d2 = np.stack([-a * np.cos(t), -a * np.sin(t), 0 * t], axis=-1)
    np.testing.assert_allclose(curvature(d1, d2), a / (a * a + c * c), rtol=1e-12)


def test_spline_through_many_points_on_a_circle_has_curvature_one_over_R():
    R = 20.0
    t = np.linspace(0.0, 2 * np.pi, 121)
    sp = NaturalCubicSpline(np.stack([R * np.cos(t), R * np.sin(t), 5 + 0 * t], axis=-1))
    sigma = np.linspace(20.0, 100.0, 400)  # away from the natural ends (kappa -> 0 there)
    np.testing.assert_allclose(sp.curvature(sigma), 1.0 / R, rtol=2e-3)
    assert sp.point(50.3).curvature == pytest.approx(float(sp.curvature(50.3)), rel=1e-10)
    _, _, kappa = sp.sample(0.1)
    assert kappa[0] == pytest.approx(0.0, abs=1e-9)  # natural end: p'' = 0


def test_spline_through_many_points_on_a_helix():
    a, c = 15.0, 4.0
    t = np.linspace(0.0, 4 * np.pi, 161)
    sp = NaturalCubicSpline(np.stack([a * np.cos(t), a * np.sin(t), c * t], axis=-1))
    sigma = np.linspace(25.0, 135.0, 300)
    np.testing.assert_allclose(sp.curvature(sigma), a / (a * a + c * c), rtol=2e-3)
