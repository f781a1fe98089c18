"""Lesson 02 checkers: fitness (14) and roulette (10), right and diagnosed wrong answers."""

import re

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
    assert check("roulette_probabilities",
                 lambda f: ((1 - f / f.sum()) / (f.size - 1), 1 / (f.size - 1)))
    keys = mistake_keys("roulette_probabilities", {
        "proportional": lambda f: (f / f.sum(), 1.0),
        "unnormalised": lambda f: (1 - f / f.sum(), 1.0),
        "over n": lambda f: ((1 - f / f.sum()) / f.size, 1 / f.size),
        "inverse": lambda f: ((1 / f) / np.sum(1 / f), 1.0),
        "shape": lambda f: (np.ones(1), 1.0),
    })
    assert keys == {"proportional": "rewards_worse", "unnormalised": "not_normalised",
                    "over n": "divide_by_n", "inverse": "inverse_fitness", "shape": "shape"}


def test_roulette_asks_for_c_and_does_not_print_the_answer():
    """Renormalising P without c is not the exercise; a wrong constant or form is named
    without the expected probabilities; the general hints carry no numbers."""
    def renormalised(f):
        p = 1 - f / f.sum()
        return p / p.sum()

    r = check("roulette_probabilities", renormalised)  # P alone, no c
    assert r.mistake == "pair" and "(P, c)" in r.message, str(r)
    r = check("roulette_probabilities",  # P right, c not worked out (left at 1)
              lambda f: (renormalised(f), 1.0))
    assert r.mistake == "c_not_found", str(r)
    r = check("roulette_probabilities",  # n + 1 instead of the right normaliser
              lambda f: ((1 - f / f.sum()) / (f.size + 1), 1 / (f.size + 1)))
    assert r.mistake == "wrong_constant", str(r)
    # f = [151.2, 141.4]: 1 - f/S = [0.4833, 0.5167], over n + 1 = 3 they add up to 1/3
    assert "add up to 0.3333, not 1" in r.message
    assert "0.4833" not in r.message and "0.5167" not in r.message
    r = check("roulette_probabilities",  # normalised, but squared brackets: not (10)
              lambda f: ((1 - f / f.sum()) ** 2 / np.sum((1 - f / f.sum()) ** 2), 1.0))
    assert r.mistake == "other", str(r)
    assert "add up to 1, but they are not proportional" in r.message
    assert "0.4833" not in r.message and "(10) gives" not in r.message
    tiers = get_exercise("roulette_probabilities").mistakes["other"]
    assert len(tiers) == 2  # no worked numbers (a fraction or a decimal) in them
    assert not any(re.search(r"\d\s*/\s*\d|\d\.\d", t) for t in tiers), tiers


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


def test_fitness_penalty_form_curvature_and_3d_length():
    """F = L + N1 + N2, F without N2 and L from xi, eta only each get their diagnosis."""
    def L2(p):
        return np.sum(np.linalg.norm(np.diff(np.asarray(p)[:, :2], axis=0), axis=1))

    def L3(p):
        return np.sum(np.linalg.norm(np.diff(np.asarray(p), axis=0), axis=1))

    keys = mistake_keys("path_fitness", {
        "added": lambda p, d, k, c: L3(p) + np.sum(p[:, 2] > d) + np.sum(k > c),
        "no N2": lambda p, d, k, c: L3(p) * (1 + np.sum(p[:, 2] > d)),
        "2-D length": lambda p, d, k, c: L2(p) * (1 + np.sum(p[:, 2] > d) + np.sum(k > c)),
    })
    assert keys == {"added": "penalty_added", "no N2": "curvature_missing",
                    "2-D length": "length_horizontal"}
    r = check("path_fitness", lambda p, d, k, c: L3(p) * (1 + np.sum(p[:, 2] > d)))
    assert "zig-zag" in r.message and "gives" not in r.message, str(r)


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
