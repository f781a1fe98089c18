"""Lesson 03 checkers: trim thrust and pitch mode of (18), right and diagnosed wrong answers."""

import math

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise


def _keys(name, answers):
    results = {label: check(name, a) for label, a in answers.items()}
    for label, r in results.items():
        assert not r.passed, label
    keys = [r.mistake for r in results.values()]
    assert len(set(keys)) == len(keys), keys
    hints = [get_exercise(name).hints_for(k)[0] for k in keys]
    assert len(set(hints)) == len(hints)
    return {label: r.mistake for label, r in results.items()}


def test_trim_thrust_right_and_wrong():
    assert check("trim_thrust", lambda v, u: -v.X_uu * abs(u) * u)
    keys = _keys("trim_thrust", {
        "sign": lambda v, u: v.X_uu * abs(u) * u,
        "per mass": lambda v, u: -v.X_uu * abs(u) * u / (v.mass - v.X_udot),
        "linear": lambda v, u: -v.X_uu * u,
        "u squared": lambda v, u: -v.X_uu * u * u,
        "none": lambda v, u: None,
    })
    assert keys == {"sign": "sign", "per mass": "per_mass", "linear": "linear_drag",
                    "u squared": "abs_missing", "none": "none"}


def _mode(v, u, inertia=None, wn_form="ok", zeta_form="ok"):
    J = inertia if inertia is not None else v.I_yy - v.M_qdot
    K = v.z_g * v.weight
    wn = {"ok": math.sqrt(K / J), "bare": math.sqrt(K), "squared": K / J}[wn_form]
    Fq = v.M_uq * (1.0 if zeta_form == "speed" else u) / J
    zeta = {"ok": -Fq / (2 * wn), "speed": -Fq / (2 * wn), "factor": -Fq / wn,
            "sign": Fq / (2 * wn)}[zeta_form]
    return wn, zeta


def test_pitch_mode_right_and_wrong():
    assert check("pitch_mode", _mode)
    keys = _keys("pitch_mode", {
        "rigid inertia": lambda v, u: _mode(v, u, inertia=v.I_yy),
        "no inertia": lambda v, u: _mode(v, u, wn_form="bare"),
        "squared": lambda v, u: _mode(v, u, wn_form="squared"),
        "factor 2": lambda v, u: _mode(v, u, zeta_form="factor"),
        "sign": lambda v, u: _mode(v, u, zeta_form="sign"),
        "design speed": lambda v, u: _mode(v, u, zeta_form="speed"),
        "one value": lambda v, u: 0.8,
    })
    assert keys == {"rigid inertia": "added_inertia", "no inertia": "missing_inertia",
                    "squared": "omega_squared", "factor 2": "damping_factor",
                    "sign": "damping_sign", "design speed": "design_speed",
                    "one value": "pair"}
