"""The physical envelope of a run, and what to say when a run leaves it.

A run of the closed loop (``auvlab.model.loop.simulate()``, and the C core behind
``--engine c``, ``fmu/closed_loop.c``, which holds the same constants) is stopped with
``meta["stop_reason"] = "diverged"`` when

* after an RK4 step, the state is not finite (in Python an arithmetic error in the step,
  OverflowError, ZeroDivisionError or a math domain error, counts as a non-finite state:
  the C core carries inf or NaN on), or
* after an RK4 step, a body velocity leaves |u_r|, |v_r|, |w_r| <= SPEED_LIMIT (10 m/s:
  five times the REMUS 100's top speed, the largest initial speed the settings accept), an
  angular rate leaves |q|, |r| <= RATE_LIMIT (10 rad/s, the largest initial rate
  accepted), or the pitch leaves |theta| < PITCH_LIMIT (pi/2: the Euler-angle kinematics
  (15) and the yaw law (52)-(55) divide by cos(theta)); or
* at a sample t_k = k T, a Frenet position error (20) leaves |x_e|, |y_e|, |z_e| <=
  PATH_DISTANCE_LIMIT (1 km).

The checks run in this order and the first that fails is reported. A state that leaves
after an RK4 step ends the run with the sample before (no row is written past the envelope;
its time and value are in the text); a sample whose position error is beyond the bound is
kept as the last row. A run outside the envelope at t = 0 raises ParameterError instead
(nothing was simulated; the settings put it there).

``meta["divergence"]`` is one line naming the time, the signal, its value and bound and the
setting most likely responsible (``likely_setting()``),
the same on both engines: the C core reports a code (``CODES``), the time and the value, and
``Divergence.describe()`` writes the text.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

from auvlab.errors import ParameterError
from auvlab.settings.scenario import ControllerGains, Remus100, Scenario

__all__ = [
    "SPEED_LIMIT", "RATE_LIMIT", "PITCH_LIMIT", "PATH_DISTANCE_LIMIT", "CODES",
    "NON_FINITE", "Divergence", "state_violation", "error_violation", "likely_setting",
]

#: |u_r|, |v_r|, |w_r| bound, m/s.
SPEED_LIMIT = 10.0
#: |q|, |r| bound, rad/s.
RATE_LIMIT = 10.0
#: |theta| must stay below this, rad.
PITCH_LIMIT = math.pi / 2
#: |x_e|, |y_e|, |z_e| bound, m.
PATH_DISTANCE_LIMIT = 1000.0

#: Code of a non-finite state (also the C core's).
NON_FINITE = 1
#: code -> (signal, index in the state vector or None, bound, unit, what left the envelope);
#: the C core (closed_loop.c, ENV_*) uses the same codes.
CODES: dict[int, tuple[str, int | None, float, str, str]] = {
    NON_FINITE: ("state", None, math.inf, "", "the state is not finite"),
    2: ("u_r", 5, SPEED_LIMIT, "m/s", "surge"),
    3: ("v_r", 6, SPEED_LIMIT, "m/s", "sway"),
    4: ("w_r", 7, SPEED_LIMIT, "m/s", "heave"),
    5: ("q", 8, RATE_LIMIT, "rad/s", "pitch rate"),
    6: ("r", 9, RATE_LIMIT, "rad/s", "yaw rate"),
    7: ("theta", 3, PITCH_LIMIT, "rad", "pitch"),
    8: ("x_e", None, PATH_DISTANCE_LIMIT, "m", "along-track error"),
    9: ("y_e", None, PATH_DISTANCE_LIMIT, "m", "cross-track error"),
    10: ("z_e", None, PATH_DISTANCE_LIMIT, "m", "vertical error"),
}
_STATE_CODES = (2, 3, 4, 5, 6, 7)

# Channel of the cascade each signal belongs to, and that channel's gains.
_CHANNEL = {"u_r": "surge", "v_r": "yaw", "w_r": "pitch", "q": "pitch", "r": "yaw",
            "theta": "pitch", "x_e": "target", "y_e": "yaw", "z_e": "pitch"}
_GAINS = {"surge": ("c1", "k4", "k5"), "pitch": ("c2", "k6", "k7", "k8"),
          "yaw": ("c3", "k9", "k10", "k11"), "target": ("k_xp", "k1")}
_INITIAL = {"u_r": "surge", "v_r": "sway", "w_r": "heave", "q": "pitch_rate",
            "r": "yaw_rate", "theta": "theta"}
#: An RK4 step dt = T / substeps above this (5 x the paper's 0.01 s) is named first.
STABLE_STEP = 0.05
#: A gain more than this many times its paper value is named.
GAIN_RATIO = 10.0
#: A vehicle coefficient this many times (or this fraction of) the REMUS 100's is named.
COEFFICIENT_RATIO = 100.0


def state_violation(x: Sequence[float]) -> tuple[int, float] | None:
    """(code, value) of the first envelope check the state vector ``x`` fails (non-finite
    first, then speeds, rates, pitch), None inside the envelope. Position errors need the
    path: see ``error_violation()``."""
    for v in x:
        if not math.isfinite(v):
            return NON_FINITE, v
    for code in _STATE_CODES:
        _, index, bound, _, _ = CODES[code]
        assert index is not None
        v = x[index]
        if (abs(v) >= bound) if code == 7 else (abs(v) > bound):
            return code, v
    return None


def error_violation(x_e: float, y_e: float, z_e: float) -> tuple[int, float] | None:
    """(code, value) if a Frenet position error is beyond PATH_DISTANCE_LIMIT."""
    for code, v in ((8, x_e), (9, y_e), (10, z_e)):
        if not abs(v) <= PATH_DISTANCE_LIMIT:
            return code, v
    return None


def likely_setting(scenario: Scenario, signal: str, time: float) -> tuple[str, str]:
    """(dotted setting name, reason) most likely to have sent ``signal`` out of the
    envelope at ``time``: a coarse integration step first, then the start itself (at
    t = 0), then a vehicle coefficient far from the REMUS 100's, then the channel's gain
    furthest above
    its paper value, then the channel's initial state; otherwise the channel's gains."""
    run, ini = scenario.run, scenario.initial
    dt = run.guidance_period / run.substeps
    if dt > STABLE_STEP:
        return ("run.guidance_period",
                f"RK4 step run.guidance_period / run.substeps = {dt:g} s (> {STABLE_STEP:g} s)")
    if time == 0.0 and signal in ("x_e", "y_e", "z_e"):
        return ("initial.xi", f"the start (initial.xi, .eta, .zeta) is more than "
                f"{PATH_DISTANCE_LIMIT:g} m from the path")
    far = _far_coefficient(scenario)
    if far is not None:
        return far
    channel = _CHANNEL.get(signal)
    names = (_GAINS[channel] if channel else tuple(f.name for f in fields(ControllerGains)))
    names = (*names, "k2", "k3")
    paper = ControllerGains()
    ratio = {n: getattr(scenario.gains, n) / getattr(paper, n) for n in names}
    worst = max(names, key=lambda n: ratio[n])
    if ratio[worst] > GAIN_RATIO:
        return (f"gains.{worst}", f"{ratio[worst]:.3g} times its paper value")
    if signal in _INITIAL:
        name = _INITIAL[signal]
        value = getattr(ini, name)
        if name == "surge" and value is not None and abs(value - run.u_rd) > 1.0:
            return ("initial.surge", f"u_r(0) = {value:g} m/s against run.u_rd = {run.u_rd:g}")
        if name != "surge" and abs(value) > 1.0:
            return (f"initial.{name}", f"{value:g} at the start")
    gains = ", ".join(f"gains.{n}" for n in names[:-2])
    return (f"gains.{names[0]}", f"or another of {gains}, or the vehicle coefficients")


def _far_coefficient(scenario: Scenario) -> tuple[str, str] | None:
    """The vehicle coefficient furthest (as a ratio, either way) from the REMUS 100's
    value, if more than COEFFICIENT_RATIO away."""
    remus = Remus100()
    best: tuple[float, str] | None = None
    for f in fields(Remus100):
        ref, value = getattr(remus, f.name), getattr(scenario.vehicle, f.name)
        if not isinstance(ref, float) or ref == 0.0 or not isinstance(value, int | float):
            continue
        ratio = abs(value / ref) if value != 0.0 else math.inf
        spread = max(ratio, 1.0 / ratio) if ratio > 0.0 else math.inf
        if spread > COEFFICIENT_RATIO and (best is None or spread > best[0]):
            best = (spread, f.name)
    if best is None:
        return None
    name = best[1]
    return (f"vehicle.{name}", f"{getattr(scenario.vehicle, name):g} against the REMUS 100's "
            f"{getattr(remus, name):g}")


@dataclass(frozen=True)
class Divergence:
    """Where and how a run left the envelope: the time (after an RK4 step, or a sample),
    the code of ``CODES`` and the value of the signal (NaN or inf for a non-finite
    state)."""

    time: float
    code: int
    value: float

    @property
    def signal(self) -> str:
        return CODES[self.code][0]

    def describe(self, scenario: Scenario) -> str:
        """The one-line text of ``meta["divergence"]``, e.g. "u_r = 87 m/s at t = 3.2 s:
        surge left the envelope (|u_r| <= 10 m/s); likely setting: gains.k4 (...)"."""
        setting, why = likely_setting(scenario, self.signal, self.time)
        return f"{self._head()}; likely setting: {setting} ({why})"

    def _head(self) -> str:
        name, _, bound, unit, what = CODES[self.code]
        if self.code == NON_FINITE:
            return (f"the state is not finite at t = {self.time:.6g} s: an overflow in one "
                    "RK4 step")
        sign = "<" if self.code == 7 else "<="
        return (f"{name} = {self.value:.4g} {unit} at t = {self.time:.6g} s: {what} left the "
                f"envelope (|{name}| {sign} {bound:.4g} {unit})")

    def as_error(self, scenario: Scenario) -> ParameterError:
        """The ParameterError raised for a run that leaves the envelope at t = 0 (nothing
        was simulated: the settings themselves put the run outside)."""
        setting, why = likely_setting(scenario, self.signal, self.time)
        section, _, field = setting.partition(".")
        value = getattr(getattr(scenario, section), field, None)
        return ParameterError(setting, value, "a start inside the physical envelope; "
                              f"{self._head()} ({why})")
