"""Seabed of eq. (58) against a direct transcription of the paper's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvlab.errors import ParameterError
from auvlab.settings.seabed import Seabed

# Sec. 5.1, typed again here (independent of the module's constants).
XI = [20, 50, 80, 10, 40, 70, 30, 60, 90, 20, 50, 80]
ETA = [-80, -80, -80, -60, -60, -60, -40, -40, -40, -20, -20, -20]
H = [11, 4, 11, 8, 14, 4, 4, 11, 8, 11, 8, 11]
K = [0.01 * k for k in [1, 5, 1, 5, 2, 5, 5, 1, 5, 1, 5, 1]]


def depth_by_hand(x: float, y: float) -> float:
    total = 0.0
    for xo, yo, h, k in zip(XI, ETA, H, K, strict=True):
        total += h * math.exp(-k * (x - xo) ** 2 - k * (y - yo) ** 2)
    return 10.0 - total


@pytest.mark.parametrize("shape", [(), (7,), (3, 4), (2, 3, 5)])
def test_depth_matches_eq58_for_any_shape(shape):
    rng = np.random.default_rng(len(shape))
    x = rng.uniform(-20, 120, size=shape)
    y = rng.uniform(-120, 20, size=shape)
    d = Seabed().depth(x, y)
    assert np.shape(d) == shape
    expected = np.vectorize(depth_by_hand)(x, y)
    np.testing.assert_allclose(d, expected, atol=1e-9)


def test_depth_broadcasts_a_grid():
    xi = np.linspace(0, 100, 11)
    eta = np.linspace(-100, 0, 6)
    d = Seabed().depth(xi[None, :], eta[:, None])
    assert d.shape == (6, 11)
    assert d[2, 4] == pytest.approx(depth_by_hand(xi[4], eta[2]), abs=1e-9)


def test_hill_tops():
    sb = Seabed()
    # hill 5 (H = 14) breaks the surface; far from every hill the bottom is at 10 m
    assert sb.depth(40.0, -60.0) == pytest.approx(depth_by_hand(40.0, -60.0), abs=1e-12)
    assert sb.depth(40.0, -60.0) < -3.9
    assert sb.depth(500.0, 500.0) == pytest.approx(10.0, abs=1e-12)


def test_custom_hills():
    sb = Seabed(xi_o=(0.0,), eta_o=(0.0,), H_o=(3.0,), k_xi=(0.1,), k_eta=(0.2,),
                base_depth=12.0)
    assert sb.depth(1.0, 2.0) == pytest.approx(12.0 - 3.0 * math.exp(-0.1 - 0.8), abs=1e-12)
    assert sb.n_hills == 1
    flat = Seabed(xi_o=(), eta_o=(), H_o=(), k_xi=(), k_eta=())
    np.testing.assert_allclose(flat.depth(np.zeros(4), np.ones(4)), 10.0)
    # clearance = water below a point
    pts = np.array([[1.0, 2.0, 5.0], [0.0, 0.0, 11.0]])
    np.testing.assert_allclose(sb.clearance(pts),
                               [12 - 3 * math.exp(-0.9) - 5.0, 12 - 3.0 - 11.0], atol=1e-12)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"H_o": (1.0, 2.0)}, "seabed.H_o"),
    ({"k_xi": (0.0,) * 12}, "seabed.k_xi"),
    ({"k_eta": (-1.0,) * 12}, "seabed.k_eta"),
    ({"H_o": (-1.0,) * 12}, "seabed.H_o"),
    ({"base_depth": 0.0}, "seabed.base_depth"),
    ({"xi_o": (float("nan"),) * 12}, "seabed.xi_o"),
])
def test_bad_seabed_is_rejected(kwargs, field):
    with pytest.raises(ParameterError) as exc:
        Seabed(**kwargs)
    assert exc.value.field == field
