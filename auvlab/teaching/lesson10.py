"""Lesson 10: the still-water pitch oscillation — exercises and analysis helpers.

Exercises:

* ``relay_df`` — the describing function N(a) = 4M/(pi a) of an ideal relay M sgn(x), the
  large-amplitude limit of the ADSMC switching term eps(s) sgn(s) of (46), (51), (55)
  with eps = k2 (1 - e^{-k3 |s|}); checked against a numerical harmonic balance (FFT of
  the relay's output for a sinusoidal input).
* ``mode_from_eigenvalue`` — period and damping ratio of a mode from an eigenvalue z of the
  sampled closed loop (one guidance period T, z = e^{sT}); checked on modes built from
  chosen (period, damping), the learner's values compared with them in per cent.

Helpers (used by the lesson; not part of the library):

* [`switching_term`][auvlab.teaching.lesson10.switching_term], the nonlinearity
  eps(s) sgn(s) itself;
* [`PitchSwitchScale`][auvlab.teaching.lesson10.PitchSwitchScale], a context manager that
  scales k2 in the pitch law (51) only, by wrapping the ``pitch_law`` the simulator calls
  (no library edit);
* [`SmoothCoupling`][auvlab.teaching.lesson10.SmoothCoupling], a context manager that
  replaces the k_y/k_z switch at pi/12 below (32) by the exact sin(a)/a everywhere;
* [`cascade_jacobian()`][auvlab.teaching.lesson10.cascade_jacobian], the Jacobian of the
  sampled closed loop over one guidance period T (guidance step + RK4 substeps) by
  central finite differences, and
  [`pitch_pair()`][auvlab.teaching.lesson10.pitch_pair], the oscillatory eigenvalue of it
  that lives in the pitch states.
"""

from __future__ import annotations

import cmath
import contextlib
import dataclasses
import math
import unittest.mock
from collections.abc import Callable
from types import TracebackType
from typing import Any, Self

import numpy as np
from numpy.typing import NDArray

from auvlab.model.control.adsmc import LoopOutput, pitch_law
from auvlab.model.vehicle import NominalModel
from auvlab.settings.limits import TINY
from auvlab.settings.scenario import ControllerGains, Scenario
from auvlab.teaching.answers import as_float, as_floats, call
from auvlab.teaching.core import Outcome, exercise, right, wrong

# ------------------------------------------------------------------ the nonlinearity


def switching_term(s: NDArray[np.float64] | float, k2: float, k3: float) -> Any:
    """eps(s) sgn(s) with eps = k2 (1 - exp(-k3 |s|)), the switching term of (51)."""
    s = np.asarray(s, dtype=float)
    return k2 * (1.0 - np.exp(-k3 * np.abs(s))) * np.sign(s)


def harmonic_balance(f: Callable[[NDArray[np.float64]], Any], a: float,
                     n: int = 4096) -> complex:
    """N(a) = (first Fourier coefficient of f(a sin wt)) / a, by FFT over one period.

    The input a sin(theta) has the complex amplitude -i a at the first harmonic; the
    output's first harmonic is b1 sin + a1 cos; N = (b1 + i a1) / a.
    """
    theta = 2.0 * math.pi * np.arange(n) / n
    y = np.asarray(f(a * np.sin(theta)), dtype=float)
    c1 = np.fft.rfft(y)[1] * 2.0 / n  # = a1 - i b1
    return complex(-c1.imag, c1.real) / a


# ------------------------------------------------------------------ runs with a change
class _PatchedPitchLaw:
    """Within the ``with`` block the simulator calls ``self.law`` where it calls the pitch
    law (51), [`pitch_law()`][auvlab.model.control.adsmc.pitch_law]; the readable derivative
    of auvlab.model.loop is the one place it is called from. A subclass changes the gains
    the law sees (``patched_gains``) and what it returns (``patched_output``)."""

    def __init__(self) -> None:
        self._patched = contextlib.ExitStack()  # holds the patch while the block runs
        self._gains: dict[tuple[int, float], tuple[ControllerGains, ControllerGains]] = {}

    def gains_with_k2(self, gains: ControllerGains, k2: float) -> ControllerGains:
        """``gains`` with another k2, built once per (gains, k2) during the block."""
        key = (id(gains), k2)
        if key not in self._gains:  # keep ``gains`` alive so its id is not reused
            self._gains[key] = (gains, dataclasses.replace(gains, k2=k2))
        return self._gains[key][1]

    def patched_gains(self, gains: ControllerGains) -> ControllerGains:
        return gains

    def patched_output(self, out: LoopOutput, model: NominalModel, u_r: float) -> LoopOutput:
        return out

    def law(self, theta: float, theta_e: float, theta_ed: float, q: float, q_dot: float,
            q_F: float, delta_s: float, d_hat_q: float, u_r: float, u_dot: float,
            model: NominalModel, gains: ControllerGains) -> LoopOutput:
        """pitch_law (51) with this patch's gains and output (same arguments)."""
        out = pitch_law(theta, theta_e, theta_ed, q, q_dot, q_F, delta_s, d_hat_q, u_r, u_dot,
                        model, self.patched_gains(gains))
        return self.patched_output(out, model, u_r)

    def __enter__(self) -> Self:
        import auvlab.model.loop as sim

        # patch.object: loop's ``pitch_law`` is an imported name, not part of its API.
        self._patched.enter_context(unittest.mock.patch.object(sim, "pitch_law", self.law))
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._patched.close()
        self._gains.clear()


class PitchSwitchScale(_PatchedPitchLaw):
    """Within the ``with`` block the simulator's pitch law (51) uses k2 * factor.

    Only the pitch loop changes (surge, yaw and the virtual target keep k2). k2 * factor
    is floored at the smallest gain the settings accept (auvlab.settings.limits.TINY = 1e-6, five
    orders of magnitude below the paper's 0.2), so a factor of 0 removes the term.
    """

    def __init__(self, factor: float) -> None:
        super().__init__()
        self.factor = float(factor)

    def patched_gains(self, gains: ControllerGains) -> ControllerGains:
        return self.gains_with_k2(gains, max(gains.k2 * self.factor, TINY))


class SmoothCoupling:
    """Within the ``with`` block the MPC model (32) uses k_y = cos(theta_e) sin(psi_e)/psi_e
    and k_z = sin(theta_e)/theta_e at every angle (no switch at pi/12)."""

    def __enter__(self) -> SmoothCoupling:
        def sinc(a: float) -> float:
            return 1.0 if a == 0.0 else math.sin(a) / a

        def smooth(theta_e: float, psi_e: float) -> tuple[float, float]:
            return math.cos(theta_e) * sinc(psi_e), sinc(theta_e)

        import auvlab.model.guidance.mpc as mpc

        self._saved = mpc.coupling_gains
        mpc.coupling_gains = smooth
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        import auvlab.model.guidance.mpc as mpc

        mpc.coupling_gains = self._saved


# ------------------------------------------------------------------ linearisation
def cascade_jacobian(scenario: Scenario, x0: list[float] | None = None,
                     rel_step: float = 1e-6) -> tuple[NDArray[np.float64], list[float]]:
    """Jacobian of the sampled closed loop x_{k+1} = Phi(x_k) over one guidance period.

    Phi is what `auvlab.model.loop.simulate` does between two samples: the guidance
    law on the errors at t_k, then ``run.substeps`` RK4 steps with the command held.
    Central differences with steps rel_step * max(1, |x_i|). The default operating point
    is the scenario's initial state (on a straight, level path started on the path this
    is the equilibrium: zero errors, fins centred, trim thrust).
    """
    from auvlab.model.loop import ClosedLoop

    loop = ClosedLoop(scenario)
    T, n_sub = scenario.run.guidance_period, scenario.run.substeps
    dt = T / n_sub

    def phi(x: NDArray[np.float64]) -> NDArray[np.float64]:
        state = [float(v) for v in x]
        cmd = loop.guidance_step(state)
        for j in range(n_sub):
            state = loop.rk4_step(j * dt, state, dt, cmd.theta_ed, cmd.psi_ed)
        return np.asarray(state)

    x = np.asarray(loop.initial_state() if x0 is None else x0, dtype=float)
    n = x.size
    J = np.zeros((n, n))
    for i in range(n):
        h = rel_step * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        J[:, i] = (phi(xp) - phi(xm)) / (2.0 * h)
    return J, [float(v) for v in x]


def pitch_pair(J: NDArray[np.float64], T: float) -> complex:
    """The oscillatory continuous-time eigenvalue s (z = e^{sT}, Im s > 0) of J whose
    eigenvector lives most in the pitch states (theta, q, w_r, delta_s) rather than the
    yaw ones (psi, r, v_r, delta_r)."""
    from auvlab.model.loop import STATE_NAMES

    z, V = np.linalg.eig(J)
    idx = {name: i for i, name in enumerate(STATE_NAMES)}
    pitch = [idx[n] for n in ("theta", "q", "w_r", "delta_s")]
    yaw = [idx[n] for n in ("psi", "r", "v_r", "delta_r")]
    best, score = complex("nan"), -1.0
    for k in range(z.size):
        s = cmath.log(complex(z[k])) / T
        if s.imag <= 0.1:
            continue
        v = np.abs(V[:, k])
        ratio = float(v[pitch].sum() / (v[yaw].sum() + 1e-300))
        if ratio > score:
            best, score = s, ratio
    return best


# ------------------------------------------------------------------ exercise: relay DF
_RELAY_CASES: tuple[tuple[float, float], ...] = ((1.0, 1.0), (0.05, 0.2), (2.5, 0.7),
                                                 (0.3, 3.0))


def _relay_reference(a: float, M: float) -> float:
    N = harmonic_balance(lambda x: M * np.sign(x), a)
    return N.real


def _first_common(per_case: list[set[str]], order: tuple[str, ...]) -> str:
    """The first key (in ``order``) that every case suspects, else the neutral "other"."""
    common = set(order)
    for keys in per_case:
        common &= keys
    return next((k for k in order if k in common), "other")


_RELAY_VARIANTS: dict[str, Callable[[float, float], float]] = {
    "phase_sign": lambda a, M: -4.0 * M / (math.pi * a),
    "missing_4_over_pi": lambda a, M: M / a,
    "half_period": lambda a, M: 2.0 * M / (math.pi * a),
    "peak_to_peak": lambda a, M: 8.0 * M / (math.pi * a),
    "amplitude_power": lambda a, M: 4.0 * M / (math.pi * a * a),
    "amplitude_power_0": lambda a, M: 4.0 * M / math.pi,
}


@exercise(
    "relay_df", lesson=10,
    title="Describing function of an ideal relay M sgn(x)",
    hints=(
        "Feed the relay a sine a sin(wt): its output is a square wave of height +-M. The "
        "describing function is the ratio of the output's first harmonic to the input's "
        "amplitude.",
        "Compute the output's first Fourier coefficients with the integrals of the lesson: "
        "b1 (against sin) and a1 (against cos). The square wave is odd and in step with "
        "the input, so one of the two vanishes.",
        "Steps: split the integral for b1 at theta = pi, where sgn(sin theta) changes; on "
        "each half the integrand is M |sin theta|; integrate sin over a half period, add "
        "the halves, multiply by 1/pi, divide by a.",
    ),
    mistakes={
        "missing_4_over_pi": (
            "The square wave's first harmonic is larger than the square wave itself: its "
            "Fourier coefficient is not M.",
            "Your N is the ratio M/a on every case: compute b1 = (1/pi) * integral over "
            "0..2 pi of M sgn(sin theta) sin theta d theta instead of taking M.",
        ),
        "half_period": (
            "The first Fourier coefficient is (1/pi) * integral over a whole period "
            "(0 to 2 pi) of y(theta) sin(theta); you seem to have integrated over half.",
            "Your value is half the right one on every case: the negative half wave "
            "contributes as much as the positive one.",
        ),
        "peak_to_peak": (
            "a is the amplitude of the input (half its peak-to-peak swing) and the output "
            "goes from -M to +M: use amplitudes, not peak-to-peak values, on both sides.",
            "Your value is twice the right one on every case.",
        ),
        "phase_sign": (
            "An ideal relay has the same sign as its input: its output harmonic is in "
            "phase with the input, so N is real and positive.",
            "Your value has the right size and the wrong sign on every case: check the "
            "sign of sgn(sin theta) sin theta.",
        ),
        "amplitude_power": (
            "The describing function is an amplitude ratio: output amplitude over input "
            "amplitude, so it falls as 1/a, not as another power of a.",
            "Divide the first harmonic's amplitude by a once.",
        ),
        "not_real": (
            "Your N is complex. A relay without hysteresis answers a sine with a square "
            "wave in step with it: the output's cos-coefficient a1 is zero, so N has no "
            "imaginary part.",
            "Evaluate a1 = (1/pi) * integral of M sgn(sin theta) cos theta over a period: "
            "the two halves cancel. Return the real number b1 / a.",
        ),
        "other": (
            "Your N does not match the harmonic balance, and not by one of the usual slips "
            "(a sign, a factor 2, a missing 4/pi, a wrong power of a). Evaluate your "
            "function at a = 1, M = 1 and at a = 2, M = 1: N must halve.",
            "Write N(a) = b1 / a and compute b1 on paper from its integral; then check that "
            "N doubles when M doubles and halves when a doubles.",
        ),
    },
)
def _check_relay(answer: Any) -> Outcome:
    per_case: list[set[str]] = []
    first_bad = ""
    for a, M in _RELAY_CASES:
        value, bad = call(answer, "relay_df", a, M)
        if bad:
            return bad
        try:
            z = complex(np.asarray(value).reshape(()))
        except (TypeError, ValueError):
            z = None
        if z is not None and math.isfinite(z.imag) and abs(z.imag) > 1e-9 * (1 + abs(z.real)):
            return wrong(f"relay_df({a}, {M}) = {z:.5g} is complex.", "not_real")
        got, bad = as_float(np.real(value) if z is not None else value, f"relay_df({a}, {M})")
        if bad:
            return bad
        assert got is not None
        want = _relay_reference(a, M)
        keys = {k for k, f in _RELAY_VARIANTS.items()
                if math.isclose(got, f(a, M), rel_tol=2e-3)}
        keys |= {"amplitude_power"} if "amplitude_power_0" in keys else set()
        per_case.append(keys)
        if not math.isclose(got, want, rel_tol=2e-3) and not first_bad:
            first_bad = f"relay_df({a}, {M}) = {got:.5g}, harmonic balance gives {want:.5g}"
    if not first_bad:
        return right("N(a) agrees with the FFT harmonic balance of M sgn(a sin wt) on "
                     f"{len(_RELAY_CASES)} amplitudes and relay heights.")
    key = _first_common(per_case, tuple(k for k in _RELAY_VARIANTS if k != "amplitude_power_0"))
    return wrong(first_bad, key)


# ------------------------------------------------------------------ exercise: pitch mode
_MODE_CASES: tuple[tuple[float, float, float], ...] = (
    (4.8, 0.086, 0.1),  # a lightly damped pitch mode like the lesson's
    (2.0, 0.5, 0.1),
    (10.0, 0.02, 0.05),
    (1.5, 0.3, 0.2),
)


def _mode_z(period: float, zeta: float, T: float) -> complex:
    wd = 2.0 * math.pi / period
    wn = wd / math.sqrt(1.0 - zeta * zeta)
    s = complex(-zeta * wn, wd)
    return cmath.exp(s * T)


def _period_variants(z: complex, T: float) -> dict[str, float]:
    s = cmath.log(z) / T
    return {
        "right": 2.0 * math.pi / abs(s.imag),
        "missing_T": 2.0 * math.pi / abs((s * T).imag),
        "missing_T_times": 2.0 * math.pi / abs(s.imag) * T * T,
        "angular_period": 1.0 / abs(s.imag),
        "natural_period": 2.0 * math.pi / abs(s),
        "no_log": 2.0 * math.pi / abs(z.imag),
        "period_sign": 2.0 * math.pi / s.imag,  # signed: wrong only when Im z < 0
        "period_sign_neg": -2.0 * math.pi / abs(s.imag),
    }


def _zeta_variants(z: complex, T: float) -> dict[str, float]:
    s = cmath.log(z) / T
    return {
        "right": -s.real / abs(s),
        "zeta_sign": s.real / abs(s),
        "sigma_not_zeta": -s.real,
        "sigma_not_zeta_sign": s.real,
        "no_log": -z.real / abs(z),
        "zeta_over_imag": -s.real / abs(s.imag),
    }


def _versus(got: float, want: float, noun: str, more: str, less: str) -> str:
    """How ``got`` compares with ``want`` in words, without giving ``want``: right, the
    wrong sign, a per-cent difference, or a factor."""
    if math.isclose(got, want, rel_tol=1e-3, abs_tol=1e-5):
        return f"the {noun} is right"
    ratio = got / want
    if ratio < 0:
        size = ("" if math.isclose(-ratio, 1.0, rel_tol=1e-3)
                else f", and its size is {-ratio:.3g} times the mode's")
        return f"the {noun} has the wrong sign{size}"
    if 0.5 <= ratio <= 2.0:
        return (f"the {noun} is {100.0 * abs(ratio - 1.0):.2g} % "
                f"{more if ratio > 1.0 else less} than the mode's")
    return f"the {noun} is {ratio:.3g} times the mode's"


_ALIAS = {"missing_T_times": "missing_T", "period_sign_neg": "period_sign",
          "sigma_not_zeta_sign": "sigma_not_zeta"}
# which mistakes each part of the answer may show; "right" means that part is right
_MODE_ORDER = ("missing_T", "no_log", "period_sign", "angular_period", "natural_period",
               "sigma_not_zeta", "zeta_sign", "zeta_over_imag")


@exercise(
    "mode_from_eigenvalue", lesson=10,
    title="Period and damping ratio of a mode from an eigenvalue of the sampled loop",
    hints=(
        "An eigenvalue z of the one-period map multiplies the mode by z every T seconds; "
        "a continuous mode e^{s t} does the same with z = e^{s T}.",
        "Invert that relation for s (z is complex, so use the complex logarithm). Then read "
        "period and damping from s with the definitions of the lesson: which part of s is "
        "the damped frequency, and which two quantities does zeta compare?",
        "Steps: (1) s from z and T; (2) the damped angular frequency from s, then the "
        "period as one full turn at that frequency (a positive time); (3) the decay rate "
        "and the natural frequency from s, then their ratio. Test it on z = e^{sT} built "
        "from an s you choose.",
    ),
    mistakes={
        "no_log": (
            "z is an eigenvalue of a discrete-time map, not a point of the s-plane: the "
            "two are related by z = e^{sT}.",
            "Take the complex logarithm of z (and divide by T) before reading period and "
            "damping.",
        ),
        "missing_T": (
            "ln(z) is the change of the mode's log over one period T, not per second.",
            "Divide ln(z) by T to get s in 1/s.",
        ),
        "angular_period": (
            "Im s is an angular frequency (rad/s): the oscillation repeats after one full "
            "turn, not after one radian.",
            "Your period is short by the same factor on every case: how many radians does "
            "one period of the oscillation take?",
        ),
        "period_sign": (
            "A period is a length of time, positive whichever of the two conjugate "
            "eigenvalues (Im s > 0 or < 0) you were given.",
            "Your period has the right size and the wrong sign: the checker passes "
            "eigenvalues with Im z < 0 as well as > 0; make the frequency positive.",
        ),
        "zeta_sign": (
            "A decaying mode has Re s < 0 and a positive damping ratio.",
            "Your zeta has the right size and the wrong sign: the decay rate is -Re s.",
        ),
        "sigma_not_zeta": (
            "You returned the decay rate (1/s) of the mode, not its damping ratio: zeta is "
            "dimensionless, the decay rate relative to the natural frequency.",
            "Divide the decay rate by the natural frequency |s| (and check its sign: zeta "
            "> 0 for a decaying mode).",
        ),
        "zeta_over_imag": (
            "The damping ratio compares the decay rate with the natural frequency |s|, not "
            "with the damped frequency Im s (they differ by sqrt(1 - zeta^2)).",
            "For the lightly damped case the two almost agree; for zeta = 0.5 they differ "
            "by 15 %: use |s|.",
        ),
        "natural_period": (
            "The oscillation you see in a run has the damped frequency Im s; |s| is the "
            "natural frequency of the undamped mode.",
            "Use Im s (not |s|) for the period.",
        ),
        "other": (
            "Your (period, zeta) differ from the mode's, and not by one of the usual slips. "
            "Build a test: pick s = -0.2 + 1.5i, T = 0.1, z = cmath.exp(s T) and call your "
            "function, and compare with the period and zeta you work out by hand from "
            "that s.",
            "Check each step on that test: your s must come back as -0.2 + 1.5i, then the "
            "period and zeta follow from the definitions of the lesson.",
        ),
    },
)
def _check_pitch_mode(answer: Any) -> Outcome:
    per_case: list[set[str]] = []
    first_bad = ""
    for idx, (period, zeta, T) in enumerate(_MODE_CASES):
        z = _mode_z(period, zeta, T)
        z = z.conjugate() if idx % 2 else z  # both eigenvalues of the conjugate pair
        value, bad = call(answer, "mode_from_eigenvalue", z, T)
        if bad:
            return bad
        numbers, bad = as_floats(value, ("period", "zeta"))
        if bad:
            return bad
        assert numbers is not None
        got_p, got_z = numbers
        ok_p = math.isclose(got_p, period, rel_tol=1e-3)
        ok_z = math.isclose(got_z, zeta, rel_tol=1e-3, abs_tol=1e-5)
        p_keys = {k for k, v in _period_variants(z, T).items()
                  if math.isclose(got_p, v, rel_tol=1e-3)}
        z_keys = {_ALIAS.get(k, k) for k, v in _zeta_variants(z, T).items()
                  if math.isclose(got_z, v, rel_tol=1e-3, abs_tol=1e-7)}
        p_keys = {_ALIAS.get(k, k) for k in p_keys}
        # a mistake in one part shows only if the other part is right or shows it too
        keys = set()
        for k in _MODE_ORDER:
            in_p, in_z = k in p_keys, k in z_keys
            if (in_p and (in_z or "right" in z_keys)) or (in_z and (in_p or "right" in p_keys)):
                keys.add(k)
        per_case.append(keys)
        if not (ok_p and ok_z) and not first_bad:
            first_bad = (f"mode_from_eigenvalue(z = {z:.6f}, T = {T}) = ({got_p:.6g} s, "
                         f"{got_z:.6g}): "
                         + _versus(got_p, period, "period", "longer", "shorter") + "; "
                         + _versus(got_z, zeta, "damping ratio", "larger", "smaller")
                         + " (the checker allows 0.1 %)")
    if not first_bad:
        return right("period and damping ratio agree with the modes z = e^(sT) were built "
                     f"from, on {len(_MODE_CASES)} cases (both signs of Im z).")
    return wrong(first_bad, _first_common(per_case, _MODE_ORDER))


# ------------------------------------------------------------------ the loop seen by eps sgn(s)
class _SwitchInput(_PatchedPitchLaw):
    """The pitch law with its switching term removed and an external input w in its place:
    delta_s' = (law without eps sgn(s2)) - w / (F_M k_delta)."""

    def __init__(self) -> None:
        super().__init__()
        self.w = 0.0

    def patched_gains(self, gains: ControllerGains) -> ControllerGains:
        return self.gains_with_k2(gains, TINY)

    def patched_output(self, out: LoopOutput, model: NominalModel, u_r: float) -> LoopOutput:
        extra = -self.w / (model.F_M * model.fin_gain_pitch(u_r))
        return out._replace(actuator_rate=out.actuator_rate + extra)


def switch_loop(scenario: Scenario, rel_step: float = 1e-6,
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(A, B, C) of the sampled linear loop seen by the pitch switching term.

    The switching term eps(s2) sgn(s2) of (51) is cut out and replaced by an input w held
    over each guidance period; A = dPhi/dx, B = dPhi/dw at the operating point (the
    scenario's initial state) and C = ds2/dx, so s2 = C x and, around the loop,
    w = f(s2) with f the switching term. Closing it with a gain N gives
    x_{k+1} = (A + N B C) x_k: with L(z) = -C (zI - A)^{-1} B the characteristic equation
    is 1 + N L(z) = 0, the describing-function condition L(e^{i w T}) = -1/N(a).
    """
    from auvlab.model.loop import ClosedLoop

    T, n_sub = scenario.run.guidance_period, scenario.run.substeps
    dt = T / n_sub
    with _SwitchInput() as inj:
        loop = ClosedLoop(scenario)

        def phi(x: NDArray[np.float64], w: float) -> NDArray[np.float64]:
            inj.w = w
            state = [float(v) for v in x]
            cmd = loop.guidance_step(state)
            for j in range(n_sub):
                state = loop.rk4_step(j * dt, state, dt, cmd.theta_ed, cmd.psi_ed)
            return np.asarray(state)

        def s2(x: NDArray[np.float64]) -> float:
            inj.w = 0.0
            rec: dict[str, float] = {}
            state = [float(v) for v in x]
            cmd = loop.guidance_step(state)
            loop.derivative(0.0, state, cmd.theta_ed, cmd.psi_ed, record=rec)
            return rec["s2"]

        x = np.asarray(loop.initial_state(), dtype=float)
        n = x.size
        A = np.zeros((n, n))
        C = np.zeros((1, n))
        for i in range(n):
            h = rel_step * max(1.0, abs(x[i]))
            xp, xm = x.copy(), x.copy()
            xp[i] += h
            xm[i] -= h
            A[:, i] = (phi(xp, 0.0) - phi(xm, 0.0)) / (2.0 * h)
            C[0, i] = (s2(xp) - s2(xm)) / (2.0 * h)
        hw = 1e-6
        B = ((phi(x, hw) - phi(x, -hw)) / (2.0 * hw)).reshape(n, 1)
    return A, B, C
