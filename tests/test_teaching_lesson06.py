"""Lesson 06 checkers: the worked solutions are RIGHT and typical wrong answers get their
own diagnosed mistake with its own hint."""

import math

import numpy as np
import pytest
from exercise_helpers import distinct_results, solution

from auvlab.teaching import check
from auvlab.teaching.lesson06 import pitch_run


@pytest.mark.parametrize("name", ["switching_gain", "surge_loop_poles", "pitch_vdot"])
def test_solution_is_right(name):
    assert check(name, solution(name)).passed


def test_switching_gain_mistakes():
    e = math.exp
    wrongs = {
        "term_not_slope": lambda s, k2, k3: k2 * (1 - e(-k3 * abs(s))) * np.sign(s),
        "sign_flipped": lambda s, k2, k3: -k2 * k3 * e(-k3 * abs(s)),
        "odd_in_s": lambda s, k2, k3: k2 * k3 * e(-k3 * s),
        "zero_on_surface": lambda s, k2, k3: k2 * k3 * e(-k3 * abs(s)) * np.sign(s) ** 2,
        "missing_k3": lambda s, k2, k3: k2 * e(-k3 * abs(s)),
        "missing_k2": lambda s, k2, k3: k3 * e(-k3 * abs(s)),
        "wrong_value": lambda s, k2, k3: k2 * k3,
        "raised": lambda s, k2, k3: 1 / 0,
        "not_callable": None,
        "nan": lambda s, k2, k3: float("nan"),
    }
    results = [check("switching_gain", f) for f in wrongs.values()]
    assert [r.mistake for r in results] == list(wrongs)
    distinct_results("switching_gain", results)
    # the most natural slip: np.sign(s), which is 0 at s = 0 (not 1), is still odd in s
    odd = check("switching_gain", lambda s, k2, k3: k2 * k3 * e(-k3 * abs(s)) * np.sign(s))
    assert odd.mistake == "odd_in_s"
    # eps itself (the old exercise) is not the slope either
    assert check("switching_gain",
                 lambda s, k2, k3: k2 * (1 - e(-k3 * abs(s)))).mistake == "term_not_slope"


def _surge(rows):
    def f(c1, k2, k3, k4, k5):
        return np.linalg.eigvals(np.array(rows(c1, k2, k3, k4, k5), dtype=float))
    return f


def test_surge_loop_poles_mistakes():
    wrongs = {
        "no_switching_term": _surge(lambda c1, k2, k3, k4, k5: [[-c1, 1, 0], [-1, -k5, c1],
                                                                 [0, -k4 * c1, 0]]),
        "no_cross_term": _surge(lambda c1, k2, k3, k4, k5: [[-c1, 1, 0],
                                                             [0, -k5 - k2 * k3, c1],
                                                             [0, -k4 * c1, 0]]),
        "no_estimate_error": _surge(lambda c1, k2, k3, k4, k5: [[-c1, 1, 0],
                                                                 [-1, -k5 - k2 * k3, 0],
                                                                 [0, -k4 * c1, 0]]),
        "adaptation_sign": _surge(lambda c1, k2, k3, k4, k5: [[-c1, 1, 0],
                                                               [-1, -k5 - k2 * k3, c1],
                                                               [0, k4 * c1, 0]]),
        "wrong_poles": _surge(lambda c1, k2, k3, k4, k5: [[-c1, 1, 0], [0, -k5, 0],
                                                           [0, -k4 * c1, 0]]),
        "count": lambda *g: np.array([-1.0, -2.0]),
    }
    results = [check("surge_loop_poles", f) for f in wrongs.values()]
    assert [r.mistake for r in results] == list(wrongs)
    distinct_results("surge_loop_poles", results)


@pytest.mark.parametrize("gain", [lambda k2, k3: k2, lambda k2, k3: k3])
def test_surge_loop_poles_switching_gain_without_k3_or_k2(gain):
    # the switching term linearised with k2 (or k3) alone instead of its slope at s = 0
    answer = _surge(lambda c1, k2, k3, k4, k5: [[-c1, 1, 0], [-1, -k5 - gain(k2, k3), c1],
                                                 [0, -k4 * c1, 0]])
    result = check("surge_loop_poles", answer)
    assert result.mistake == "switching_slope"
    assert "Exercise 1" in result.hint


def _vdot(adapt_sign=1.0, use_hat=False, k7=True, qd_sign=1.0, drop=None, factor=1.0,
          qF_in_tt=1.0, qF_in_qd=1.0):
    def f(log, g):
        tt = log["theta_e"] - log["theta_ed"]
        tt_dot = log["q"] - qF_in_tt * log["q_F"]
        qt = log["q"] - qF_in_qd * log["q_F"] + qd_sign * g.k6 * tt
        qt_dot = log["q_dot"] + qd_sign * g.k6 * tt_dot
        dt = log["d_hat_q"] if use_hat else log["d_q"] - log["d_hat_q"]
        sign = 1.0 if use_hat else adapt_sign
        parts = {"th": tt * tt_dot, "q": qt * qt_dot,
                 "d": -sign * dt * log["d_hat_q_dot"] / (g.k7 if k7 else 1.0),
                 "s": log["s2"] * log["s2_dot"]}
        parts.pop(drop, None)
        return factor * sum(parts.values())
    return f


def _closed_form(log, g):
    tt = log["theta_e"] - log["theta_ed"]
    qt = log["q"] - log["q_F"] + g.k6 * tt
    s = log["s2"]
    eps = g.k2 * (1 - np.exp(-g.k3 * np.abs(s)))
    return -g.k6 * tt**2 - g.c2 * qt**2 - g.k8 * s**2 - eps * np.abs(s)


def test_pitch_vdot_mistakes():
    wrongs = {
        "adaptation_sign": _vdot(adapt_sign=-1.0),
        "d_hat_not_tilde": _vdot(use_hat=True),
        "k7_factor": _vdot(k7=False),
        "q_d_sign": _vdot(qd_sign=-1.0),
        "missing_term": _vdot(drop="s"),
        "factor": _vdot(factor=0.5),
        "closed_form": _closed_form,
        "bad_log_use": lambda log, g: log["theta_tilde"],
        "shape": lambda log, g: 0.0,
    }
    results = [check("pitch_vdot", f) for f in wrongs.values()]
    assert [r.mistake for r in results] == list(wrongs)
    distinct_results("pitch_vdot", results)
    assert "s2 part" in check("pitch_vdot", _vdot(drop="s")).message


@pytest.mark.parametrize("kw", [{"qF_in_tt": 0.0}, {"qF_in_qd": 0.0},
                                {"qF_in_tt": 0.0, "qF_in_qd": 0.0},
                                {"qF_in_tt": -1.0, "qF_in_qd": -1.0}],
                         ids=["theta_e_dot=q", "q_d=-k6*th", "both", "q_F sign flipped"])
def test_pitch_vdot_dropping_q_F_is_not_the_closed_form(kw):
    # right on the run (q_F = 0 there) but not on the random logs: this used to be told
    # "Your function is the closed form"
    result = check("pitch_vdot", _vdot(**kw))
    assert result.mistake == "drops_q_F"
    assert "q_F = 0" in result.hint and "closed form" not in result.hint


def test_pitch_vdot_closed_form_without_q_F_is_the_closed_form():
    def closed_no_qF(log, g):
        return _closed_form({**log, "q_F": 0.0 * log["q_F"]}, g)
    assert check("pitch_vdot", closed_no_qF).mistake == "closed_form"


def test_pitch_run_saturates_and_vdot_matches_where_free():
    run = pitch_run(duration=6.0)
    sat = run["saturated"] > 0.5
    assert sat[100:400].all() and not sat[:50].any() and not sat[-50:].any()
    free = ~sat
    assert np.max(run["V_dot_num"][free]) <= 1e-8
    assert np.allclose(run["V_dot_num"][free], run["V_dot_closed"][free], atol=1e-7)
