"""Lesson 10 checkers and helpers: solutions RIGHT, typical mistakes diagnosed apart, the
harmonic balance and the run wrappers behave."""

import cmath
import math

import numpy as np
import pytest
from exercise_helpers import solution

import auvlab.model.guidance.mpc as mpc
import auvlab.model.loop as sim
from auvlab.teaching import check
from auvlab.teaching.core import get_exercise
from auvlab.teaching.lesson10 import (
    PitchSwitchScale,
    SmoothCoupling,
    harmonic_balance,
    switching_term,
)


def test_solutions_are_right():
    for name in ("relay_df", "mode_from_eigenvalue"):
        assert check(name, solution(name)).passed


RELAY = {
    "missing_4_over_pi": lambda a, M: M / a,
    "half_period": lambda a, M: 2 * M / (math.pi * a),
    "peak_to_peak": lambda a, M: 8 * M / (math.pi * a),
    "phase_sign": lambda a, M: -4 * M / (math.pi * a),
    "amplitude_power": lambda a, M: 4 * M / (math.pi * a * a),
    "not_real": lambda a, M: 4 * M / (math.pi * a) * (1 + 0.5j),
    "other": lambda a, M: 4 * a / (math.pi * M),  # a and M swapped: no specific slip
}


@pytest.mark.parametrize("key", list(RELAY))
def test_relay_mistakes(key):
    result = check("relay_df", RELAY[key])
    assert not result.passed and result.mistake == key


def _mode(f):
    def g(z, T):
        return f(z, T, cmath.log(z) / T)
    return g


MODE = {
    "no_log": lambda z, T, s: (2 * math.pi / abs(z.imag), -z.real / abs(z)),
    "missing_T": lambda z, T, s: (2 * math.pi / abs((s * T).imag), -s.real / abs(s)),
    "angular_period": lambda z, T, s: (1 / abs(s.imag), -s.real / abs(s)),
    "zeta_sign": lambda z, T, s: (2 * math.pi / abs(s.imag), s.real / abs(s)),
    "natural_period": lambda z, T, s: (2 * math.pi / abs(s), -s.real / abs(s)),
    "sigma_not_zeta": lambda z, T, s: (2 * math.pi / abs(s.imag), -s.real),
    "period_sign": lambda z, T, s: (2 * math.pi / s.imag, -s.real / abs(s)),
    "zeta_over_imag": lambda z, T, s: (2 * math.pi / abs(s.imag), -s.real / abs(s.imag)),
    "other": lambda z, T, s: (1.0, 0.3),
}


@pytest.mark.parametrize("key", list(MODE))
def test_mode_mistakes(key):
    result = check("mode_from_eigenvalue", _mode(MODE[key]))
    assert not result.passed and result.mistake == key


def test_relay_complex_answer_is_not_cast_silently():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning from a cast to float
        result = check("relay_df", RELAY["not_real"])
    assert result.mistake == "not_real"
    # a complex number with a zero imaginary part is a real answer
    assert check("relay_df", lambda a, M: complex(4 * M / (math.pi * a), 0.0)).passed


def test_negative_period_on_one_case_is_the_sign_slip():
    result = check("mode_from_eigenvalue",
                   _mode(lambda z, T, s: (-2 * math.pi / abs(s.imag), -s.real / abs(s))))
    assert result.mistake == "period_sign"


def test_common_mistakes_and_distinct_hints():
    assert check("relay_df", lambda a, M: float("nan")).mistake == "nan"
    assert check("mode_from_eigenvalue", lambda z, T: 1.0).mistake == "pair"
    for name, keys in (("relay_df", RELAY), ("mode_from_eigenvalue", MODE)):
        ex = get_exercise(name)
        assert len({ex.mistakes[k][0] for k in keys}) == len(keys)


def test_harmonic_balance_of_the_switching_term():
    k2, k3 = 0.2, 30.0
    small = harmonic_balance(lambda s: switching_term(s, k2, k3), 1e-5)
    big = harmonic_balance(lambda s: switching_term(s, k2, k3), 10.0)
    assert abs(small.real / (k2 * k3) - 1) < 1e-3 and abs(small.imag) < 1e-9
    assert abs(big.real / (4 * k2 / (math.pi * 10.0)) - 1) < 0.01
    # a linear gain has N = gain, a pure delay-free odd function has no phase
    assert abs(harmonic_balance(lambda x: 3.0 * x, 0.7) - 3.0) < 1e-9


def test_wrappers_restore_the_library():
    before_p, before_c = sim.pitch_law, mpc.coupling_gains
    with PitchSwitchScale(0.5):
        assert sim.pitch_law is not before_p
    with SmoothCoupling():
        k_y, k_z = mpc.coupling_gains(0.1, 0.0)
        assert np.isclose(k_z, math.sin(0.1) / 0.1)
    assert sim.pitch_law is before_p and mpc.coupling_gains is before_c


def test_pitch_switch_scale_changes_the_trajectory():
    """The wrapper must reach the integrator: a refactor of the simulator that stops
    calling auvlab.model.loop.pitch_law would make lesson 10's experiment a no-op."""
    from auvlab.studies.experiments import paper_scenario

    sc = paper_scenario("still_mpc").with_changes(run={"duration": 6.0})
    plain = np.asarray(sim.simulate(sc)["delta_s"])
    with PitchSwitchScale(0.0):
        removed = np.asarray(sim.simulate(sc)["delta_s"])
    with PitchSwitchScale(1.0):
        same = np.asarray(sim.simulate(sc)["delta_s"])
    assert np.max(np.abs(removed - plain)) > 1e-3  # rad: the switching term matters
    assert np.max(np.abs(same - plain)) < 1e-9  # factor 1 is the library's law
    assert np.all(np.isfinite(removed))


def test_switch_loop_without_feedback_is_the_loop_without_the_switching_term():
    from auvlab.studies.experiments import paper_scenario
    from auvlab.teaching.lesson10 import cascade_jacobian, switch_loop

    wp = ((0.0, -10.0, 5.0), (0.0, -40.0, 5.0), (0.0, -70.0, 5.0))
    sc = paper_scenario("still_mpc", wp).with_changes(initial={"eta": -10.0, "zeta": 5.0})
    A, B, C = switch_loop(sc)
    with PitchSwitchScale(0.0):
        J, _ = cascade_jacobian(sc)
    assert np.allclose(A, J, atol=1e-6)
    assert B.shape == (A.shape[0], 1) and C.shape == (1, A.shape[0])
    assert np.abs(B).max() > 0 and np.abs(C).max() > 0


def test_the_message_shows_a_small_period_slip_without_the_answer():
    """2 pi/|s| instead of 2 pi/Im s on the first case (period 4.8 s, zeta 0.086) gives
    4.8 sqrt(1 - 0.086^2) = 4.78222 s, 0.37 % short: the message must show enough digits
    and the comparison, not a rounded 4.782 next to the mode's 4.8 s."""
    result = check("mode_from_eigenvalue", _mode(MODE["natural_period"]))
    assert result.mistake == "natural_period"
    assert "4.78222 s" in result.message
    assert "period is 0.37 % shorter" in result.message
    assert "damping ratio is right" in result.message
    assert "4.8 s" not in result.message  # the mode's period is not printed


def test_the_message_shows_the_zeta_over_imag_slip():
    """-Re s/Im s = zeta/sqrt(1 - zeta^2) = 0.086/0.996295 = 0.0863198 against 0.086."""
    result = check("mode_from_eigenvalue", _mode(MODE["zeta_over_imag"]))
    assert result.mistake == "zeta_over_imag"
    assert "0.0863198" in result.message
    assert "damping ratio is 0.37 % larger" in result.message
    assert "period is right" in result.message


def test_a_wrong_sign_and_a_factor_are_put_in_words():
    sign = check("mode_from_eigenvalue", _mode(MODE["zeta_sign"]))
    assert "damping ratio has the wrong sign" in sign.message
    angular = check("mode_from_eigenvalue", _mode(MODE["angular_period"]))
    assert "period is 0.159 times the mode's" in angular.message  # 1/(2 pi)


def test_the_page_does_not_work_the_exercise_and_imports_hint():
    from pathlib import Path

    page = (Path(__file__).resolve().parent.parent / "lessons"
            / "10_pitch_oscillation.py").read_text(encoding="utf-8")
    assert "from auvlab.teaching import check, hint" in page
    before = page[:page.index('print(check("mode_from_eigenvalue"')]
    for worked in ("np.log(z", "-\\mathrm{Re}\\,s/|s|", "\\omega_n = |s|",
                   "\\omega_d = \\mathrm{Im}\\,s", "2.0 * math.pi / s_pitch.imag"):
        assert worked not in before, worked
