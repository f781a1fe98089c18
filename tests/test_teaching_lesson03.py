"""Lesson 03 checkers: trim thrust and pitch mode of (18), right and diagnosed wrong answers."""

import math

from exercise_helpers import mistake_keys

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise


def test_trim_thrust_right_and_wrong():
    assert check("trim_thrust", lambda v, u: -v.X_uu * abs(u) * u)
    keys = mistake_keys("trim_thrust", {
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
    keys = mistake_keys("pitch_mode", {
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


def test_pitch_mode_weight_order_and_unit_mistakes():
    """G taken as the mass (kg), the pair returned as (zeta, omega_n) and omega_n in Hz
    each get their own diagnosis, with more than one hint level."""
    def with_mass(v, u):
        J = v.I_yy - v.M_qdot
        wn = math.sqrt(v.z_g * v.mass / J)  # kg, not N: 1/sqrt(g) too small
        return wn, -v.M_uq * u / J / (2 * wn)

    def swapped(v, u):
        wn, zeta = _mode(v, u)
        return zeta, wn

    def in_hertz(v, u):
        wn, zeta = _mode(v, u)
        return wn / (2 * math.pi), zeta

    keys = mistake_keys("pitch_mode", {"mass": with_mass, "swapped": swapped,
                                       "Hz": in_hertz})
    assert keys == {"mass": "mass_for_weight", "swapped": "swapped", "Hz": "hertz"}
    ex = get_exercise("pitch_mode")
    for key in ("mass_for_weight", "swapped", "hertz", "omega_other", "zeta_other"):
        assert len(ex.mistakes[key]) >= 2, key
    assert "newtons" in ex.mistakes["mass_for_weight"][0]
    # at 1 m/s (the first case): zeta = 2 / 8.33 / (2 sqrt(0.0196 * 299 / 8.33)) = 0.1431,
    # omega_n = 0.8388 rad/s, so the swapped pair reads (0.1431, 0.8388)
    r = check("pitch_mode", swapped)
    assert "(0.1431, 0.8388)" in r.message and "(zeta, omega_n)" in r.message, str(r)


def test_library_answers_are_recognised():
    """The library's trim thrust and the lesson's own linearisation are not answers."""
    import numpy as np

    from auvlab.model.vehicle import NominalModel
    from auvlab.teaching.lesson03 import pitch_state_space

    r = check("trim_thrust", lambda v, u: NominalModel.from_vehicle(v, 1.0).trim_thrust(u))
    assert r.mistake == "library" and "library" in r.hint

    def by_eigenvalues(v, u):
        lam = np.linalg.eigvals(pitch_state_space(v, u).A)[0]
        return abs(lam), -lam.real / abs(lam)

    r = check("pitch_mode", by_eigenvalues)
    assert r.mistake == "library"


def test_hints_do_not_state_the_answers():
    trim = get_exercise("trim_thrust")
    text = " ".join(trim.hints + tuple(t for ts in trim.mistakes.values() for t in ts))
    assert "-X_uu u|u|" not in text and "-F_u u_r / F_X" not in text
    pitch = get_exercise("pitch_mode")
    text = " ".join(pitch.hints + tuple(t for ts in pitch.mistakes.values() for t in ts))
    assert "sqrt(F_M z_g G)" not in text and "-F_q(0) / (2 omega_n)" not in text
