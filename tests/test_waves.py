"""Wave kinematics against closed forms and independent numerics (auvlab.model.waves)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from auvlab.errors import ParameterError
from auvlab.model.waves import (
    WaveComponents,
    WaveField,
    jonswap,
    pierson_moskowitz,
    wave_components,
    wavenumber,
)
from auvlab.settings.scenario import DEG, GRAVITY, WaveSettings

G = GRAVITY


def regular(**kw: object) -> WaveField:
    return WaveField.from_settings(WaveSettings(kind="regular", **kw))  # type: ignore[arg-type]


# ---------------------------------------------------------------- dispersion
def test_deep_water_dispersion_closed_form() -> None:
    w = 2 * math.pi / 6.0
    assert wavenumber(w) == pytest.approx(w * w / G, rel=1e-15)
    c = wave_components(WaveSettings(kind="regular", period=6.0))
    assert c.wavenumber[0] == pytest.approx(4 * math.pi**2 / (G * 36.0), rel=1e-14)
    assert c.amplitude == (0.5,)


@pytest.mark.parametrize("depth", [0.05, 0.5, 2.0, 5.0, 20.0, 100.0, 5000.0])
@pytest.mark.parametrize("period", [1.0, 4.0, 6.0, 12.0, 40.0])
def test_finite_depth_dispersion_matches_brentq(depth: float, period: float) -> None:
    w = 2 * math.pi / period
    k_ref = brentq(lambda k: G * k * math.tanh(k * depth) - w * w, 1e-12, 1e3,
                   xtol=1e-15, rtol=1e-14)
    k = wavenumber(w, depth)
    assert k == pytest.approx(k_ref, rel=1e-11)
    assert w * w == pytest.approx(G * k * math.tanh(k * depth), rel=1e-12)


def test_dispersion_limits_shallow_and_deep() -> None:
    w, h = 0.01, 2.0
    assert wavenumber(w, h) == pytest.approx(w / math.sqrt(G * h), rel=1e-4)
    w = 3.0
    assert wavenumber(w, 200.0) == pytest.approx(w * w / G, rel=1e-14)


def test_wavenumber_rejects_bad_input() -> None:
    with pytest.raises(ParameterError, match="depth"):
        wavenumber(1.0, -1.0)
    with pytest.raises(ParameterError, match="omega"):
        wavenumber(0.0)


# ---------------------------------------------------------------- regular wave kinematics
def test_orbital_speed_amplitude_deep_closed_form() -> None:
    # H = 1 m, T = 6 s, depth 5 m: a w e^{-k d} = 0.5 * 1.0472 * exp(-0.5589) = 0.2994 m/s
    f = regular(height=1.0, period=6.0, direction=0.0)
    t = np.linspace(0.0, 6.0, 2001)
    u, v, w = f.velocity_many(t, 0.0, 0.0, 5.0)
    w0 = 2 * math.pi / 6
    amp = 0.5 * w0 * math.exp(-w0 * w0 / G * 5.0)
    assert amp == pytest.approx(0.2994, abs=5e-4)
    assert np.max(np.abs(u)) == pytest.approx(amp, rel=1e-5)
    assert np.max(np.abs(w)) == pytest.approx(amp, rel=1e-5)
    assert np.max(np.abs(v)) < 1e-15
    assert f.velocity_bound(5.0) == pytest.approx(amp * math.sqrt(2), rel=1e-12)


def test_orbit_is_a_circle_in_deep_water() -> None:
    f = regular(height=1.0, period=6.0, direction=30 * DEG, phase=0.4)
    speeds = []
    for t in np.linspace(0.0, 6.0, 37):
        u, v, w = f.velocity(float(t), 3.0, -7.0, 4.0)
        speeds.append(u * u + v * v + w * w)
    assert np.ptp(speeds) < 1e-14
    assert math.sqrt(speeds[0]) == pytest.approx(
        0.5 * (2 * math.pi / 6) * math.exp(-wavenumber(2 * math.pi / 6) * 4.0), rel=1e-12)


def test_horizontal_velocity_along_direction() -> None:
    beta = 45 * DEG
    f = regular(direction=beta)
    u, v, _ = f.velocity(0.7, 1.0, 2.0, 3.0)
    assert math.atan2(v, u) % math.pi == pytest.approx(beta, abs=1e-12)


@pytest.mark.parametrize("depth", [math.inf, 8.0])
def test_vertical_velocity_is_minus_dsurface_dt(depth: float) -> None:
    # zeta is positive down, the elevation positive up: w_w(zeta=0) = -d(elevation)/dt
    f = regular(height=1.2, period=5.0, direction=20 * DEG, phase=1.1, water_depth=depth)
    x, y, h = 4.0, -2.5, 1e-5
    for t in (0.0, 0.9, 2.3, 4.1):
        de = (f.elevation(t + h, x, y) - f.elevation(t - h, x, y)) / (2 * h)
        assert f.velocity(t, x, y, 0.0)[2] == pytest.approx(-de, abs=1e-8)


def test_surface_crest_moves_toward_direction() -> None:
    # crest at the origin at t = 0 (phase 0); a quarter period later it has moved
    # c T / 4 along beta, c = omega / k
    beta = 60 * DEG
    f = regular(height=1.0, period=6.0, direction=beta)
    w = 2 * math.pi / 6
    c = w / wavenumber(w)
    d = c * 1.5
    assert f.elevation(1.5, d * math.cos(beta), d * math.sin(beta)) == pytest.approx(0.5)
    assert f.elevation(0.0, 0.0, 0.0) == pytest.approx(0.5)


def test_finite_depth_velocity_closed_form() -> None:
    h, z, x, t = 10.0, 3.0, 5.0, 1.7
    f = regular(height=1.0, period=8.0, direction=0.0, water_depth=h)
    w = 2 * math.pi / 8
    k = wavenumber(w, h)
    chi = k * x - w * t
    u_ref = 0.5 * w * math.cosh(k * (h - z)) / math.sinh(k * h) * math.cos(chi)
    w_ref = -0.5 * w * math.sinh(k * (h - z)) / math.sinh(k * h) * math.sin(chi)
    u, v, ww = f.velocity(t, x, 0.0, z)
    assert (u, v, ww) == pytest.approx((u_ref, 0.0, w_ref), abs=1e-14)
    # no flow through the seabed, and the deep limit
    assert f.velocity(t, x, 0.0, h)[2] == pytest.approx(0.0, abs=1e-15)
    deep = regular(height=1.0, period=8.0, direction=0.0)
    shallow_deep = regular(height=1.0, period=8.0, direction=0.0, water_depth=1e4)
    assert shallow_deep.velocity(t, x, 0.0, z) == pytest.approx(deep.velocity(t, x, 0.0, z),
                                                                abs=1e-12)


def test_huge_depth_does_not_overflow() -> None:
    # the largest finite depth the settings accept (auvlab.settings.limits): k h = 4e5 would
    # overflow a naive cosh(k (h - z)) / sinh(k h)
    f = regular(period=1.0, water_depth=1e5)
    assert all(math.isfinite(c) for c in f.velocity(0.0, 0.0, 0.0, 2.0))
    with pytest.raises(ParameterError, match=r"waves\.water_depth.*1e5\] or inf"):
        regular(period=1.0, water_depth=1e6)


def test_encounter_frequency_from_vehicle_motion() -> None:
    # head seas: a point moving at U against the waves sees omega_e = omega + k U
    f = regular(height=1.0, period=6.0, direction=0.0)
    w = 2 * math.pi / 6
    k = wavenumber(w)
    U = 1.0
    te = 2 * math.pi / (w + k * U)
    p = (0.3, -1.0 * 0.3, 0.0, 2.0)  # t, xi = -U t, eta, zeta
    a = f.velocity(*p)
    b = f.velocity(p[0] + te, -U * (p[0] + te), 0.0, 2.0)
    assert a == pytest.approx(b, abs=1e-13)


def test_calm_returns_zeros() -> None:
    f = WaveField.from_settings(WaveSettings(kind="none"))
    assert f.is_calm
    assert f.velocity(1.0, 2.0, 3.0, 4.0) == (0.0, 0.0, 0.0)
    assert f.elevation(1.0, 2.0, 3.0) == 0.0
    assert f.velocity_bound() == 0.0


def test_above_surface_uses_surface_value() -> None:
    f = regular()
    assert f.velocity(1.0, 2.0, 3.0, -0.5) == f.velocity(1.0, 2.0, 3.0, 0.0)


# ---------------------------------------------------------------- spectra
@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
def test_spectral_peak_and_moment(gamma: float) -> None:
    hs, tp = 1.0, 6.0
    wp = 2 * math.pi / tp
    w = np.linspace(0.3, 4.0, 200001)
    s = jonswap(w, hs, tp, gamma)
    assert w[np.argmax(s)] == pytest.approx(wp, abs=2e-4)
    m0 = quad(lambda x: float(jonswap(np.array([x]), hs, tp, gamma)[0]), 0.05, 40.0,
              points=[wp], limit=400)[0]
    assert m0 == pytest.approx(hs**2 / 16, rel=0.015)  # DNV's A_gamma is approximate


def test_pierson_moskowitz_moment_exact() -> None:
    m0 = quad(lambda x: float(pierson_moskowitz(np.array([x]), 2.0, 8.0)[0]), 0.0, np.inf)[0]
    assert m0 == pytest.approx(4.0 / 16, rel=1e-8)
    assert np.allclose(jonswap(np.linspace(0.1, 3, 50), 2.0, 8.0, 1.0),
                       pierson_moskowitz(np.linspace(0.1, 3, 50), 2.0, 8.0))


@pytest.mark.parametrize("spectrum", ["pierson-moskowitz", "jonswap"])
@pytest.mark.parametrize("binning", ["equal-area", "equal-spacing"])
def test_irregular_variance_is_hs2_over_16(spectrum: str, binning: str) -> None:
    s = WaveSettings(kind="irregular", height=1.0, period=6.0, spectrum=spectrum,
                     components=400, seed=3)
    c = wave_components(s, binning=binning)
    assert len(c) == 400
    assert c.variance() == pytest.approx(1.0 / 16, rel=0.03)
    # and from a long record of the surface at a fixed point (an independent estimate)
    f = WaveField(c)
    t = np.arange(0.0, 20000.0, 0.5)
    e = f.elevation(t, 0.0, 0.0)
    assert np.var(e) == pytest.approx(1.0 / 16, rel=0.05)


@pytest.mark.parametrize("spectrum", ["pierson-moskowitz", "jonswap"])
def test_components_crowd_round_the_peak(spectrum: str) -> None:
    s = WaveSettings(kind="irregular", period=6.0, spectrum=spectrum, components=300)
    w = np.array(wave_components(s).omega)
    assert np.all(np.diff(w) > 0)
    gaps = np.diff(w)
    i = int(np.argmin(gaps))
    assert 0.5 * (w[i] + w[i + 1]) == pytest.approx(2 * math.pi / 6, rel=0.03)
    # energy-weighted spectrum estimate from equal-spacing bins also peaks there
    c = wave_components(s, binning="equal-spacing")
    assert c.omega[int(np.argmax(c.amplitude))] == pytest.approx(2 * math.pi / 6, rel=0.03)


def test_irregular_wavenumbers_follow_dispersion() -> None:
    c = wave_components(WaveSettings(kind="irregular", water_depth=6.0, components=30))
    for w, k in zip(c.omega, c.wavenumber, strict=True):
        assert w * w == pytest.approx(G * k * math.tanh(k * 6.0), rel=1e-12)


def test_seed_reproducible_and_distinct() -> None:
    a = wave_components(WaveSettings(kind="irregular", seed=7))
    b = wave_components(WaveSettings(kind="irregular", seed=7))
    c = wave_components(WaveSettings(kind="irregular", seed=8))
    assert a == b
    assert a.phase != c.phase
    assert a.omega == c.omega  # only the phases are random
    assert all(0.0 <= p < 2 * math.pi for p in a.phase)


# ---------------------------------------------------------------- vectorised forms
@pytest.mark.parametrize("kind", ["none", "regular", "irregular"])
@pytest.mark.parametrize("depth", [math.inf, 7.0])
def test_velocity_many_agrees_with_velocity(kind: str, depth: float) -> None:
    f = WaveField.from_settings(WaveSettings(kind=kind, water_depth=depth, components=25,
                                             spectrum="jonswap"))
    rng = np.random.default_rng(1)
    t = rng.uniform(0, 100, 50)
    x = rng.uniform(-50, 50, 50)
    y = rng.uniform(-50, 50, 50)
    z = rng.uniform(-1, 10, 50)
    u, v, w = f.velocity_many(t, x, y, z)
    for i in range(50):
        ref = f.velocity(float(t[i]), float(x[i]), float(y[i]), float(z[i]))
        assert (u[i], v[i], w[i]) == pytest.approx(ref, abs=1e-13)


def test_velocity_many_broadcasts() -> None:
    f = regular()
    u, v, w = f.velocity_many(np.linspace(0, 6, 7)[:, None], 0.0, 0.0, np.array([1.0, 2.0]))
    assert u.shape == v.shape == w.shape == (7, 2)
    assert isinstance(f.elevation(0.0, 0.0, 0.0), float)
    assert f.elevation(np.zeros(3), 0.0, 0.0).shape == (3,)


def test_components_validated() -> None:
    with pytest.raises(ParameterError, match="waves.omega"):
        WaveComponents((0.1, 0.2), (1.0,), (0.1, 0.2), (0.0, 0.0))
    with pytest.raises(ParameterError, match="waves.amplitude"):
        WaveComponents((-0.1,), (1.0,), (0.1,), (0.0,))
    with pytest.raises(ParameterError, match="waves.binning"):
        wave_components(WaveSettings(kind="irregular"), binning="log")
    arr = wave_components(WaveSettings(kind="regular")).as_arrays()
    assert set(arr) == {"amplitude", "omega", "wavenumber", "phase"}
