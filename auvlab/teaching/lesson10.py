"""Lesson 10: the still-water pitch oscillation — exercises and analysis helpers.

Exercises:

* ``relay_df`` — the describing function N(a) = 4M/(pi a) of an ideal relay M sgn(x), the
  large-amplitude limit of the ADSMC switching term eps(s) sgn(s) of (46), (51), (55)
  with eps = k2 (1 - e^{-k3 |s|}); checked against a numerical harmonic balance (FFT of
  the relay's output for a sinusoidal input).
* ``mode_from_eigenvalue`` — period and damping ratio of a mode from an eigenvalue z of the
  sampled closed loop (one guidance period T): s = ln(z)/T; checked against the closed
  form on modes built from chosen (period, damping).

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
import dataclasses
import math
from collections.abc import Callable
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvlab.controllers.adsmc import LoopOutput, pitch_law
from auvlab.params import Scenario
from auvlab.teaching.answers import as_float, as_pair, call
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
class PitchSwitchScale:
    """Within the ``with`` block the simulator's pitch law (51) uses k2 * factor.

    Only the pitch loop changes (surge, yaw and the virtual target keep k2). A factor
    of 0 is applied as 1e-12 because the gains must stay > 0.
    """

    def __init__(self, factor: float) -> None:
        self.factor = float(factor)
        self._saved: Callable[..., LoopOutput] | None = None

    def __enter__(self) -> PitchSwitchScale:
        factor = max(self.factor, 1e-12)
        cache: dict[int, Any] = {}

        def scaled(*args: Any) -> LoopOutput:
            gains = args[-1]
            key = id(gains)
            if key not in cache:
                cache[key] = (gains, dataclasses.replace(gains, k2=gains.k2 * factor))
            return pitch_law(*args[:-1], cache[key][1])

        import auvlab.simulation as sim

        self._saved = sim.pitch_law
        sim.pitch_law = scaled
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        import auvlab.simulation as sim

        assert self._saved is not None
        sim.pitch_law = self._saved


class SmoothCoupling:
    """Within the ``with`` block the MPC model (32) uses k_y = cos(theta_e) sin(psi_e)/psi_e
    and k_z = sin(theta_e)/theta_e at every angle (no switch at pi/12)."""

    def __enter__(self) -> SmoothCoupling:
        def sinc(a: float) -> float:
            return 1.0 if a == 0.0 else math.sin(a) / a

        def smooth(theta_e: float, psi_e: float) -> tuple[float, float]:
            return math.cos(theta_e) * sinc(psi_e), sinc(theta_e)

        import auvlab.guidance.mpc as mpc

        self._saved = mpc.coupling_gains
        mpc.coupling_gains = smooth
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        import auvlab.guidance.mpc as mpc

        mpc.coupling_gains = self._saved


# ------------------------------------------------------------------ linearisation
def cascade_jacobian(scenario: Scenario, x0: list[float] | None = None,
                     rel_step: float = 1e-6) -> tuple[NDArray[np.float64], list[float]]:
    """Jacobian of the sampled closed loop x_{k+1} = Phi(x_k) over one guidance period.

    Phi is what `auvlab.simulation.simulate` does between two samples: the guidance
    law on the errors at t_k, then ``run.substeps`` RK4 steps with the command held.
    Central differences with steps rel_step * max(1, |x_i|). The default operating point
    is the scenario's initial state (on a straight, level path started on the path this
    is the equilibrium: zero errors, fins centred, trim thrust).
    """
    from auvlab.simulation import ClosedLoop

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
    """The oscillatory eigenvalue s = ln(z)/T (Im s > 0) of J whose eigenvector lives most
    in the pitch states (theta, q, w_r, delta_s) rather than the yaw ones (psi, r, v_r,
    delta_r)."""
    from auvlab.simulation import STATE_NAMES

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


@exercise(
    "relay_df", lesson=10,
    title="Describing function of an ideal relay M sgn(x)",
    hints=(
        "Feed the relay a sine a sin(wt): its output is a square wave of height +-M. The "
        "describing function is the ratio of the output's first harmonic to the input's "
        "amplitude.",
        "The first harmonic of a square wave of height M has the amplitude (4/pi) M (the "
        "Fourier series of a square wave); the relay adds no phase.",
        "N(a) = (4/pi) M / a, a real number that falls as 1/a.",
    ),
    mistakes={
        "missing_4_over_pi": (
            "The square wave's first harmonic is larger than the square wave itself: the "
            "Fourier coefficient b1 = (2/pi) * integral over a half period of M sin.",
            "Your N is the ratio M/a: it misses the factor of the first harmonic.",
        ),
        "half_period": (
            "The first Fourier coefficient is (1/pi) * integral over a whole period "
            "(0 to 2 pi) of y(theta) sin(theta); you seem to have integrated over half.",
            "Your value is half the right one on every case.",
        ),
        "peak_to_peak": (
            "a is the amplitude of the input (half its peak-to-peak swing) and the output "
            "goes from -M to +M: use amplitudes, not peak-to-peak values, on both sides.",
            "Your value is twice the right one on every case.",
        ),
        "phase_sign": (
            "An ideal relay has the same sign as its input: its output harmonic is in "
            "phase with the input, so N is real and positive.",
            "Check the sign of your result.",
        ),
        "amplitude_power": (
            "The describing function is an amplitude ratio: output amplitude over input "
            "amplitude, so it falls as 1/a, not as another power of a.",
            "Divide by a once.",
        ),
    },
)
def _check_relay(answer: Any) -> Outcome:
    for a, M in _RELAY_CASES:
        value, bad = call(answer, "relay_df", a, M)
        if bad:
            return bad
        got, bad = as_float(np.real_if_close(value), f"relay_df({a}, {M})")
        if bad:
            return bad
        assert got is not None
        want = _relay_reference(a, M)
        if math.isclose(got, want, rel_tol=2e-3):
            continue
        shown = f"relay_df({a}, {M}) = {got:.5g}, harmonic balance gives {want:.5g}"
        if math.isclose(got, -want, rel_tol=2e-3):
            return wrong(shown, "phase_sign")
        if math.isclose(got, M / a, rel_tol=2e-3):
            return wrong(shown, "missing_4_over_pi")
        if math.isclose(got, want / 2.0, rel_tol=2e-3):
            return wrong(shown, "half_period")
        if math.isclose(got, 2.0 * want, rel_tol=2e-3):
            return wrong(shown, "peak_to_peak")
        if any(math.isclose(got, 4.0 * M / (math.pi * a**p), rel_tol=2e-3) for p in (0, 2)):
            return wrong(shown, "amplitude_power")
        return wrong(shown, "missing_4_over_pi")
    return right("N(a) = 4M/(pi a) agrees with the FFT harmonic balance of M sgn(a sin wt) "
                 f"on {len(_RELAY_CASES)} amplitudes and relay heights.")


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


@exercise(
    "mode_from_eigenvalue", lesson=10,
    title="Period and damping ratio of a mode from an eigenvalue of the sampled loop",
    hints=(
        "An eigenvalue z of the one-period map multiplies the mode by z every T seconds; "
        "a continuous mode e^{s t} does the same with z = e^{s T}.",
        "Invert: s = ln(z)/T (complex logarithm). The damped frequency is Im s, and the "
        "damping ratio compares the decay -Re s with the natural frequency |s|.",
        "s = cmath.log(z) / T; period = 2 pi / |Im s|; zeta = -Re s / |s|.",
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
            "Im s is an angular frequency (rad/s); one period is a full turn of 2 pi.",
            "period = 2 pi / Im s, not 1 / Im s.",
        ),
        "zeta_sign": (
            "A decaying mode has Re s < 0 and a positive damping ratio.",
            "zeta = -Re s / |s|.",
        ),
        "natural_period": (
            "The oscillation you see in a run has the damped frequency Im s; |s| is the "
            "natural frequency of the undamped mode.",
            "Use Im s (not |s|) for the period.",
        ),
    },
)
def _check_pitch_mode(answer: Any) -> Outcome:
    for period, zeta, T in _MODE_CASES:
        z = _mode_z(period, zeta, T)
        value, bad = call(answer, "mode_from_eigenvalue", z, T)
        if bad:
            return bad
        pair, bad = as_pair(value, "(period, zeta)")
        if bad:
            return bad
        assert pair is not None
        got_p, bad = as_float(pair[0], "period")
        if bad:
            return bad
        got_z, bad = as_float(pair[1], "zeta")
        if bad:
            return bad
        assert got_p is not None and got_z is not None
        shown = (f"mode_from_eigenvalue(z = {z:.5f}, T = {T}) = ({got_p:.4g} s, {got_z:.4g}); "
                 f"z is a mode of period {period} s, damping {zeta}")
        ok_p = math.isclose(got_p, period, rel_tol=1e-3)
        ok_z = math.isclose(got_z, zeta, rel_tol=1e-3, abs_tol=1e-5)
        if ok_p and ok_z:
            continue
        s = cmath.log(z) / T
        if any(math.isclose(got_p, p, rel_tol=1e-3) for p in (period / T, period * T)):
            return wrong(shown, "missing_T")
        if math.isclose(got_z, -zeta, rel_tol=1e-3) and ok_p:
            return wrong(shown, "zeta_sign")
        if ok_z and math.isclose(got_p, 1.0 / s.imag, rel_tol=1e-3):
            return wrong(shown, "angular_period")
        if ok_z and math.isclose(got_p, 2.0 * math.pi / abs(s), rel_tol=1e-3):
            return wrong(shown, "natural_period")
        if abs(z.imag) > 0 and (math.isclose(got_p, 2.0 * math.pi / abs(z.imag), rel_tol=1e-3)
                                or math.isclose(got_z, -z.real / abs(z), rel_tol=1e-3)):
            return wrong(shown, "no_log")
        if not ok_p and ok_z:
            return wrong(shown, "angular_period")
        return wrong(shown, "no_log")
    return right("period 2 pi / Im s and damping -Re s / |s| with s = ln(z)/T agree with "
                 f"the modes z = e^(sT) were built from, on {len(_MODE_CASES)} cases.")


# ------------------------------------------------------------------ the loop seen by eps sgn(s)
class _SwitchInput:
    """The pitch law with its switching term removed and an external input w in its place:
    delta_s' = (law without eps sgn(s2)) - w / (F_M k_delta)."""

    def __init__(self) -> None:
        self.w = 0.0
        self._saved: Callable[..., LoopOutput] | None = None

    def __enter__(self) -> _SwitchInput:
        import auvlab.simulation as sim

        cache: dict[int, Any] = {}

        def law(*args: Any) -> LoopOutput:
            gains, model, u_r = args[-1], args[-2], args[8]
            key = id(gains)
            if key not in cache:
                cache[key] = (gains, dataclasses.replace(gains, k2=1e-12))
            out = pitch_law(*args[:-1], cache[key][1])
            extra = -self.w / (model.F_M * model.fin_gain_pitch(u_r))
            return out._replace(actuator_rate=out.actuator_rate + extra)

        self._saved = sim.pitch_law
        sim.pitch_law = law
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        import auvlab.simulation as sim

        assert self._saved is not None
        sim.pitch_law = self._saved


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
    from auvlab.simulation import ClosedLoop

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
