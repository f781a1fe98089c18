"""Particle encoding (12)-(13) for the three planes, and the initialisations."""

from __future__ import annotations

import numpy as np
import pytest

from auvlab.errors import ParameterError
from auvlab.planning.encoding import Encoding

START, END = (0.0, -10.0, 5.0), (100.0, -100.0, 5.0)


def test_horizontal_layout_is_eq13_without_zeta():
    enc = Encoding(START, END, 5, "horizontal")
    assert enc.dimension == 8
    x = np.array([[1, 2, 3, 4, -11, -12, -13, -14.0]])
    w = enc.decode(x)
    assert w.shape == (1, 6, 3)
    np.testing.assert_allclose(w[0, 0], START)
    np.testing.assert_allclose(w[0, -1], END)
    np.testing.assert_allclose(w[0, 1:-1, 0], [1, 2, 3, 4])  # xi_1..xi_4 first
    np.testing.assert_allclose(w[0, 1:-1, 1], [-11, -12, -13, -14])  # then eta
    np.testing.assert_allclose(w[0, :, 2], 5.0)  # depth fixed at the start's
    np.testing.assert_allclose(enc.encode(w), x)


def test_3d_layout():
    enc = Encoding((0.0, 0.0, 2.0), (10.0, 0.0, 6.0), 4, "3d")
    assert enc.dimension == 9
    x = np.arange(9.0).reshape(1, 1, 9) + 1  # extra batch axis
    w = enc.decode(x)
    assert w.shape == (1, 1, 5, 3)
    np.testing.assert_allclose(w[0, 0, 1:-1], [[1, 4, 7], [2, 5, 8], [3, 6, 9]])
    np.testing.assert_allclose(enc.encode(w), x)


def test_vertical_plane_keeps_waypoints_in_the_plane():
    enc = Encoding(START, (100.0, -100.0, 8.0), 5, "vertical")
    assert enc.dimension == 8
    x = np.array([10.0, 30, 60, 90, 4, 3, 2, 6])
    w = enc.decode(x)
    np.testing.assert_allclose(w[1:-1, 0], [10, 30, 60, 90])
    np.testing.assert_allclose(w[1:-1, 2], [4, 3, 2, 6])
    # eta on the vertical plane through start and end: eta = -10 - 0.9 xi
    np.testing.assert_allclose(w[1:-1, 1], -10.0 - 0.9 * w[1:-1, 0])
    np.testing.assert_allclose(enc.encode(w), x)
    with pytest.raises(ParameterError) as exc:
        Encoding((0.0, 0.0, 1.0), (0.0, 50.0, 1.0), 5, "vertical")
    assert exc.value.field == "end"


def test_line_initialisation_is_eq12_with_one_r4_per_waypoint():
    enc = Encoding(START, END, 5)
    x = enc.initial_positions(200, np.random.default_rng(0), "line")
    w = enc.decode(x)
    d = np.asarray(END) - np.asarray(START)
    rel = w[:, 1:-1] - np.asarray(START)
    # on the straight line: cross product with the direction vanishes
    np.testing.assert_allclose(rel[..., 0] * d[1] - rel[..., 1] * d[0], 0.0, atol=1e-9)
    frac = rel[..., 0] / d[0] * 5  # = k + r4
    r4 = frac - np.arange(1, 5)
    assert r4.min() >= -0.5 and r4.max() <= 0.5
    assert r4.min() < -0.45 and r4.max() > 0.45  # the whole range is used


def test_jitter_initialisation_spreads_each_coordinate():
    enc = Encoding(START, END, 5)
    w = enc.decode(enc.initial_positions(300, np.random.default_rng(1), "jitter"))
    k = np.arange(1, 5)
    r4_xi = w[:, 1:-1, 0] / 20.0 - k  # xi = 0 + 20 (k + r4)
    r4_eta = (w[:, 1:-1, 1] + 10.0) / -18.0 - k  # eta = -10 - 18 (k + r4)
    for r4 in (r4_xi, r4_eta):
        assert r4.min() >= -0.5 and r4.max() <= 0.5
    assert np.abs(r4_xi - r4_eta).max() > 0.5  # independent per coordinate


def test_lateral_initialisation_offsets_across_the_line():
    enc = Encoding(START, END, 5)
    spread = 30.0
    w = enc.decode(enc.initial_positions(400, np.random.default_rng(2), "lateral", spread))
    d = np.asarray(END[:2]) - np.asarray(START[:2])
    u = d / np.linalg.norm(d)
    nrm = np.array([-u[1], u[0]])
    rel = w[:, 1:-1, :2] - np.asarray(START[:2])
    along = rel @ u / np.linalg.norm(d) * 5 - np.arange(1, 5)
    across = rel @ nrm
    assert along.min() >= -0.5 - 1e-9 and along.max() <= 0.5 + 1e-9
    assert across.min() >= -spread and across.max() <= spread
    assert across.min() < -0.9 * spread and across.max() > 0.9 * spread


def test_lateral_in_the_vertical_plane_offsets_depth():
    enc = Encoding((0.0, -50.0, 5.0), (100.0, -50.0, 5.0), 5, "vertical")
    w = enc.decode(enc.initial_positions(200, np.random.default_rng(3), "lateral",
                                         depth_spread=2.0))
    np.testing.assert_allclose(w[..., 1], -50.0)
    assert np.abs(w[:, 1:-1, 2] - 5.0).max() <= 2.0
    assert np.abs(w[:, 1:-1, 2] - 5.0).max() > 1.8


def test_initialisation_is_seeded():
    enc = Encoding(START, END, 5)
    for init in ("line", "jitter", "lateral"):
        a = enc.initial_positions(20, np.random.default_rng(9), init)
        b = enc.initial_positions(20, np.random.default_rng(9), init)
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ParameterError) as exc:
        enc.initial_positions(20, np.random.default_rng(9), "everywhere")
    assert exc.value.field == "init"
