"""Lesson 02 checkers: fitness (14) and roulette (10), right and diagnosed wrong answers."""

import numpy as np
from exercise_helpers import mistake_keys

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise


def _F(p, depth, kappa, c_max, rule="deeper", one=1.0, n2="count", L="poly"):
    p = np.asarray(p)
    st = np.diff(p, axis=0)
    length = {"poly": np.sum(np.linalg.norm(st, axis=1)),
              "chord": np.linalg.norm(p[-1] - p[0])}[L]
    n1 = np.sum(p[:, 2] > depth) if rule == "deeper" else np.sum(p[:, 2] < depth)
    count = np.sum(kappa > c_max) if n2 == "count" else np.sum(kappa[kappa > c_max])
    return length * (one + n1 + count)


def test_fitness_right_and_wrong():
    assert check("path_fitness", _F)
    keys = mistake_keys("path_fitness", {
        "inequality": lambda *a: _F(*a, rule="shallower"),
        "no 1": lambda *a: _F(*a, one=0.0),
        "summed curvature": lambda *a: _F(*a, n2="sum"),
        "chord": lambda *a: _F(*a, L="chord"),
        "nan": lambda *a: float("nan"),
    })
    assert keys == {"inequality": "inside_inequality", "no 1": "missing_one",
                    "summed curvature": "curvature_summed", "chord": "length_chord",
                    "nan": "nan"}


def test_roulette_right_and_wrong():
    assert check("roulette_probabilities", lambda f: (1 - f / f.sum()) / (f.size - 1))
    keys = mistake_keys("roulette_probabilities", {
        "proportional": lambda f: f / f.sum(),
        "unnormalised": lambda f: 1 - f / f.sum(),
        "over n": lambda f: (1 - f / f.sum()) / f.size,
        "inverse": lambda f: (1 / f) / np.sum(1 / f),
        "shape": lambda f: np.ones(1),
    })
    assert keys == {"proportional": "rewards_worse", "unnormalised": "not_normalised",
                    "over n": "divide_by_n", "inverse": "inverse_fitness", "shape": "shape"}


def _F_inner(p, depth, kappa, c_max):
    """Counts over the inner samples only (the end points left out)."""
    p = np.asarray(p)
    length = np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))
    return length * (1 + np.sum(p[1:-1, 2] > depth[1:-1]) + np.sum(kappa[1:-1] > c_max))


def _F_ge(p, depth, kappa, c_max):
    """Ties counted: >= instead of >."""
    p = np.asarray(p)
    length = np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))
    return length * (1 + np.sum(p[:, 2] >= depth) + np.sum(kappa >= c_max))


def test_fitness_end_samples_and_ties():
    keys = mistake_keys("path_fitness", {"inner only": _F_inner, ">=": _F_ge})
    assert keys == {"inner only": "ends_excluded", ">=": "not_strict"}


def test_library_answers_are_recognised():
    from auvlab.planning import pso
    from auvlab.planning.fitness import score_samples

    r = check("roulette_probabilities", pso.roulette_probabilities)
    assert r.mistake == "library" and "library" in r.hint
    r = check("path_fitness", lambda p, d, k, c: score_samples(p, k, None, c))
    assert r.mistake == "library"


def test_roulette_hints_do_not_state_the_normaliser():
    ex = get_exercise("roulette_probabilities")
    text = " ".join(ex.hints + tuple(t for tiers in ex.mistakes.values() for t in tiers))
    assert "n - 1" not in text and "N/2 - 1" not in text
