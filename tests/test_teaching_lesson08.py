"""Lesson 08 checkers: the worked solutions are RIGHT, typical mistakes get their own
diagnosis and hints."""

import math

import numpy as np
import pytest
from exercise_helpers import solution

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise


def test_solutions_are_right():
    for name in ("airy_orbital_speed", "rudder_ms_reduction"):
        assert check(name, solution(name)).passed


def _airy_variant(kind):
    def f(H, T_w, d, g=9.81):
        w = 2 * math.pi / T_w
        k = w * w / g
        if kind == "full_height":
            return w * H * math.exp(-k * d)
        if kind == "displacement":  # the circle's radius: omega forgotten
            return H / 2 * math.exp(-k * d)
        if kind == "no_decay":
            return w * H / 2
        if kind == "growth":
            return w * H / 2 * math.exp(k * d)
        if kind == "wave_number":
            return w * H / 2 * math.exp(-(w / g) * d)
        if kind == "cycle_frequency":  # omega = 1/T_w everywhere
            f = 1 / T_w
            return f * H / 2 * math.exp(-f * f / g * d)
        if kind == "other":
            return H / T_w
        raise AssertionError(kind)
    return f


AIRY_MISTAKES = ("displacement", "full_height", "no_decay", "growth", "wave_number",
                 "cycle_frequency", "other")


@pytest.mark.parametrize("kind", AIRY_MISTAKES)
def test_airy_mistakes(kind):
    result = check("airy_orbital_speed", _airy_variant(kind))
    assert not result.passed and result.mistake == kind


def test_the_radius_instead_of_the_speed_is_named():
    """Forgetting the factor omega returns the circle's radius (m), not the speed (m/s):
    for H = 1 m, T_w = 6 s, d = 5 m, k = (2 pi/6)^2/9.81 = 0.11179 1/m and the radius is
    0.5 e^{-5 k} = 0.2859 m (the speed is 0.2994 m/s)."""
    def radius(H, T_w, d, g=9.81):
        return H / 2 * math.exp(-(2 * math.pi / T_w) ** 2 / g * d)

    result = check("airy_orbital_speed", radius)
    assert not result.passed and result.mistake == "displacement"
    assert "0.2859" in result.message and "0.2994" not in result.message


def _rudder_variant(kind):
    def f(t_m, d_m, t_l, d_l, window):
        t0, t1 = window

        def ms(t, d):
            t, d = np.asarray(t), np.asarray(d)
            m = np.ones_like(t, bool) if kind == "whole_run" else (t >= t0) & (t <= t1)
            x = d[m] * (180 / np.pi if kind == "degrees" else 1.0)
            v = float(np.mean(np.abs(x) if kind == "mean_abs" else x**2))
            v = v * 1.5 if kind == "ms_other" else v
            return math.sqrt(v) if kind == "rms" else v

        a, b = ms(t_m, d_m), ms(t_l, d_l)
        red = {"denominator": 100 * (b - a) / a, "reduction_sign": -100 * (1 - a / b),
               "reduction_scale": 1 - a / b,
               "reduction_other": 100 * a / b}.get(kind, 100 * (1 - a / b))
        return a, b, red
    return f


RUDDER_MISTAKES = ("whole_run", "rms", "degrees", "mean_abs", "denominator",
                   "reduction_sign", "reduction_scale", "ms_other", "reduction_other")


@pytest.mark.parametrize("kind", RUDDER_MISTAKES)
def test_rudder_mistakes(kind):
    result = check("rudder_ms_reduction", _rudder_variant(kind))
    assert not result.passed and result.mistake == kind


def test_the_page_imports_the_hint_it_tells_the_learner_to_call():
    from pathlib import Path

    page = (Path(__file__).resolve().parent.parent / "lessons"
            / "08_los_vs_mpc_waves.py").read_text(encoding="utf-8")
    assert 'hint("airy_orbital_speed", 2)' in page
    assert "from auvlab.teaching import check, hint" in page


def test_common_mistakes_and_distinct_hints():
    assert check("rudder_ms_reduction", None).mistake == "not_callable"
    assert check("rudder_ms_reduction", lambda *a: (1.0, 2.0)).mistake == "pair"
    assert check("rudder_ms_reduction", lambda *a: (np.nan, 1.0, 2.0)).mistake == "nan"
    assert check("airy_orbital_speed", lambda *a: 1 / 0).mistake == "raised"
    for name, keys in (("airy_orbital_speed", AIRY_MISTAKES),
                       ("rudder_ms_reduction", RUDDER_MISTAKES)):
        ex = get_exercise(name)
        firsts = [ex.mistakes[k][0] for k in keys]
        assert len(set(firsts)) == len(keys)
