"""A fixed-step co-simulation master for the plant and controller FMUs
([`auvlab.fmu.parts`][auvlab.fmu.parts]), Jacobi or Gauss-Seidel.

The communication points are t_n = n H. Between them each part integrates alone with its
inputs held (zero-order hold). Write y_n for the plant's outputs at t_n (pose, velocities,
accelerations; the accelerations depend directly on the plant's inputs) and u_n for the
controller's outputs (the actuator states delta_s, delta_r, X_tau; no direct feedthrough):

* **Jacobi** -- both parts step from t_n on the values at t_n: the controller with y_n,
  the plant with u_n (the two steps are independent and could run in parallel);
  then the plant's inputs are set to u_{n+1} and y_{n+1} is read (feedthrough resolved).
* **Gauss-Seidel** -- the controller steps first with y_n and gives u_{n+1}; the plant
  then steps over [t_n, t_{n+1}] with u_{n+1} held and gives y_{n+1}.

Both hold a coupling signal constant over a step, so the coupling error is first order
in H: ||x(t) - x_H(t)|| = C H + O(H^2) on a fixed horizon as long as the loop stays
stable (docs/fmu.md, lesson 11). Gauss-Seidel gives the plant the newer actuator values,
which halves the delay in the loop (one step instead of two in the cycle plant ->
controller -> plant); its error constant and its stability limit differ from Jacobi's.

**Your own controller**: anything with the two methods of
[`ControllerProtocol`][auvlab.fmu.master.ControllerProtocol] (``start`` and ``step``) in
place of the controller FMU, or the path of another FMU with the controller FMU's inputs
and outputs ([`FMUController`][auvlab.fmu.master.FMUController] wraps one).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from auvlab.errors import ParameterError
from auvlab.fmu.parts import ACTUATORS, CONTROLLER_INPUTS, PLANT_OUTPUTS, STATE
from auvlab.model.envelope import Divergence, error_violation, state_violation
from auvlab.results.trajectory import Trajectory
from auvlab.settings.scenario import Scenario

SCHEMES: tuple[str, ...] = ("jacobi", "gauss-seidel")
#: Compared signals: position (m) and attitude (rad).
POSITION: tuple[str, ...] = ("xi", "eta", "zeta")
ATTITUDE: tuple[str, ...] = ("theta", "psi")


@runtime_checkable
class ControllerProtocol(Protocol):
    """What the master needs from a controller (the controller FMU or your own).

    ``measured`` maps each name of
    [`CONTROLLER_INPUTS`][auvlab.fmu.parts.CONTROLLER_INPUTS] (xi, eta, zeta, theta, psi,
    u_r, v_r, w_r, q, r, u_dot, q_dot, r_dot; SI units, rad) to its value. Both methods
    return the actuator commands ``(delta_s, delta_r, X_tau)`` in rad, rad, N.
    """

    def start(self, t0: float, measured: Mapping[str, float]) -> tuple[float, float, float]:
        """Initialise at time ``t0``; return the commands at ``t0`` (they must not depend
        on ``measured``'s accelerations, which are those of the plant's start inputs)."""
        ...

    def step(self, t: float, h: float,
             measured: Mapping[str, float]) -> tuple[float, float, float]:
        """Advance from ``t`` to ``t + h`` with ``measured`` held; return the commands at
        ``t + h``."""
        ...


class CoupledStopError(Exception):
    """Raised by a controller's ``step`` to end the run: normally (the FMU wrapper: at the
    path end), or because the run diverged, when ``divergence`` says when and what (a
    text, or an auvlab.model.envelope.Divergence, which the master describes for its
    scenario; the FMU wrapper: a position error left the envelope)."""

    def __init__(self, message: str, divergence: Divergence | str | None = None) -> None:
        super().__init__(message)
        self.divergence = divergence


def _start_values(fmu_path: str | Path, scenario: Scenario,
                  names: set[str]) -> dict[str, object]:
    from auvlab.fmu.cosim import fmu_capacities, start_values

    values = start_values(scenario, *fmu_capacities(fmu_path))
    return {k: v for k, v in values.items() if k in names}


class FMUSlave:
    """A co-simulation FMU (FMI 2.0 or 3.0) driven through fmpy by value names."""

    def __init__(self, fmu_path: str | Path, start: Mapping[str, object] | None = None,
                 t0: float = 0.0, instance: str = "part") -> None:
        from fmpy import extract, read_model_description

        self.path = str(fmu_path)
        md = read_model_description(self.path)
        self.version = md.fmiVersion
        self.variables = {v.name: v for v in md.modelVariables}
        self._unzip = extract(self.path)
        kwargs: dict[str, Any] = dict(guid=md.guid, unzipDirectory=self._unzip,
                                      modelIdentifier=md.coSimulation.modelIdentifier,
                                      instanceName=instance)
        if self.version.startswith("3"):
            from fmpy.fmi3 import FMU3Slave

            self.fmu: Any = FMU3Slave(**kwargs)
            self.fmu.instantiate()
        else:
            from fmpy.fmi2 import FMU2Slave

            self.fmu = FMU2Slave(**kwargs)
            self.fmu.instantiate()
            self.fmu.setupExperiment(startTime=t0)
        for name, value in (start or {}).items():
            self._set_typed(name, value)
        if self.version.startswith("3"):
            self.fmu.enterInitializationMode(startTime=t0)
        else:
            self.fmu.enterInitializationMode()
        self.ended = False
        self._time = t0

    def _vr(self, names: Sequence[str]) -> list[int]:
        try:
            return [self.variables[n].valueReference for n in names]
        except KeyError as exc:
            raise ParameterError("fmu", self.path, f"an FMU with the variable {exc}") from None

    def _set_typed(self, name: str, value: object) -> None:
        var = self.variables[name]
        vr = [var.valueReference]
        three = self.version.startswith("3")
        if var.type in ("Real", "Float64"):
            (self.fmu.setFloat64 if three else self.fmu.setReal)(vr, [float(value)])  # type: ignore[arg-type]
        elif var.type in ("Integer", "Int32"):
            (self.fmu.setInt32 if three else self.fmu.setInteger)(vr, [int(value)])  # type: ignore[call-overload]
        else:
            self.fmu.setBoolean(vr, [bool(value)])

    def set(self, names: Sequence[str], values: Sequence[float]) -> None:
        """Set Real (Float64) variables."""
        f = self.fmu.setFloat64 if self.version.startswith("3") else self.fmu.setReal
        f(self._vr(names), [float(x) for x in values])

    def get(self, names: Sequence[str]) -> list[float]:
        """Get Real (Float64) variables."""
        f = self.fmu.getFloat64 if self.version.startswith("3") else self.fmu.getReal
        return list(f(self._vr(names)))

    def exit_initialization(self) -> None:
        self.fmu.exitInitializationMode()

    def do_step(self, t: float, h: float) -> bool:
        """One communication step; False if the FMU ended the run in it (FMI 2.0 Discard,
        FMI 3.0 terminateSimulation). Raises fmpy's FMICallException on an error."""
        from fmpy.fmi1 import FMICallException

        if self.version.startswith("3"):
            _, terminate, _, last = self.fmu.doStep(t, h)
            self.ended = bool(terminate)
            self._time = float(last) if self.ended else t + h
            return not self.ended
        try:
            self.fmu.doStep(t, h)
        except FMICallException as exc:
            if exc.status != 2:
                raise
            from fmpy.fmi2 import fmi2LastSuccessfulTime

            self.ended = True
            self._time = float(self.fmu.getRealStatus(fmi2LastSuccessfulTime))
            return False
        self._time = t + h
        return True

    @property
    def time(self) -> float:
        """The FMU's time after the last step (where it ended the run, if it did)."""
        return self._time

    def get_boolean(self, name: str) -> bool:
        """A Boolean variable."""
        return bool(self.fmu.getBoolean(self._vr([name]))[0])

    def free(self) -> None:
        import shutil

        with contextlib.suppress(Exception):  # after an error or a Discard it may fail
            self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self._unzip, ignore_errors=True)


class FMUController:
    """A controller FMU (the controller part, or any FMU with inputs
    [`CONTROLLER_INPUTS`][auvlab.fmu.parts.CONTROLLER_INPUTS] and outputs
    [`ACTUATORS`][auvlab.fmu.parts.ACTUATORS]) behind
    [`ControllerProtocol`][auvlab.fmu.master.ControllerProtocol].

    ``scenario``: its settings are given as start values to the FMU's parameters of the
    same names (an FMU without them keeps its own).
    """

    def __init__(self, fmu_path: str | Path, scenario: Scenario | None = None) -> None:
        variables = _model_variables(fmu_path)  # read once: checked here, used by start()
        causality = {v.name: v.causality for v in variables}
        self._parameters = {v.name for v in variables if v.causality == "parameter"}
        missing = [n for n in CONTROLLER_INPUTS if causality.get(n) != "input"]
        missing += [n for n in ACTUATORS if causality.get(n) != "output"]
        if missing:
            raise ParameterError("controller", str(fmu_path),
                                 "an FMU with the controller's inputs and outputs (missing "
                                 + ", ".join(missing) + ")")
        self.path = fmu_path
        self.scenario = scenario
        self.slave: FMUSlave | None = None

    def start(self, t0: float, measured: Mapping[str, float]) -> tuple[float, float, float]:
        params: dict[str, object] = {}
        if self.scenario is not None:
            params = _start_values(self.path, self.scenario, self._parameters)
        self.slave = FMUSlave(self.path, params, t0, instance="controller")
        self.slave.set(CONTROLLER_INPUTS, [measured[n] for n in CONTROLLER_INPUTS])
        self.slave.exit_initialization()
        ds, dr, X = self.slave.get(ACTUATORS)
        return ds, dr, X

    def step(self, t: float, h: float,
             measured: Mapping[str, float]) -> tuple[float, float, float]:
        assert self.slave is not None, "start() first"
        self.slave.set(CONTROLLER_INPUTS, [measured[n] for n in CONTROLLER_INPUTS])
        going = self.slave.do_step(t, h)
        ds, dr, X = self.slave.get(ACTUATORS)
        if not going:
            divergence: Divergence | str | None = None
            if not self.slave.get_boolean("path_end"):
                x_e, y_e, z_e = self.slave.get(("x_e", "y_e", "z_e"))
                violation = error_violation(x_e, y_e, z_e)
                divergence = (Divergence(self.slave.time, *violation) if violation else
                              f"the controller ended the run at t = {self.slave.time:.6g} s")
            raise CoupledStopError("the controller ended the run", divergence)
        return ds, dr, X

    def close(self) -> None:
        if self.slave is not None:
            self.slave.free()
            self.slave = None


def _describe(divergence: Divergence | str, scenario: Scenario) -> str:
    """``meta["divergence"]``'s text, as the closed loop writes it."""
    return divergence if isinstance(divergence, str) else divergence.describe(scenario)


def _model_variables(path: str | Path) -> list[Any]:
    from fmpy import read_model_description

    return list(read_model_description(str(path)).modelVariables)


@dataclass
class CoupledRun:
    """The samples of one coupled run at the communication points t_n = n H."""

    scheme: str
    step: float
    t: np.ndarray
    signals: dict[str, np.ndarray]
    #: "duration", "controller ended the run" or "diverged" (as ``meta["stop_reason"]``
    #: of auvlab.model.loop.simulate)
    stop_reason: str
    seconds: float
    #: when ``stop_reason == "diverged"``: when and what (else None)
    divergence: str | None = None

    def trajectory(self) -> Trajectory:
        """The run as a [`Trajectory`][auvlab.results.trajectory.Trajectory] (t first, then the
        plant's outputs and the actuators); a diverged run has ``meta["divergence"]``."""
        meta: dict[str, object] = {"scheme": self.scheme, "step": self.step,
                                   "stop_reason": self.stop_reason}
        if self.divergence is not None:
            meta["divergence"] = self.divergence
        return Trajectory({"t": self.t, **self.signals}, meta)


def check_options(scheme: str, step: float, period: float, duration: float) -> None:
    """ParameterError naming the option (``--scheme``, ``--step``) unless ``scheme`` is
    one of [`SCHEMES`][auvlab.fmu.master.SCHEMES] and ``step`` is > 0, a divisor or a
    multiple of the guidance period and at most the duration."""
    if scheme not in SCHEMES:
        raise ParameterError("--scheme", scheme, "jacobi or gauss-seidel")
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
        raise ParameterError("--step", step, "a communication step H > 0 (s)")
    ratio = step / period
    if not (abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio) and round(ratio) >= 1) and \
            not abs(period / step - round(period / step)) < 1e-9 * (period / step):
        raise ParameterError("--step", step, "a divisor or a multiple of "
                             f"run.guidance_period = {period} s (so that the samples at "
                             "k T can be compared)")
    if step > duration:
        raise ParameterError("--step", step, f"at most the duration {duration} s")


def cosimulate(plant_fmu: str | Path, controller: str | Path | ControllerProtocol,
               scenario: Scenario, step: float, scheme: str = "jacobi",
               duration: float | None = None) -> CoupledRun:
    """Couple the plant FMU with a controller on the fixed communication step ``step``.

    Args:
        plant_fmu: a built plant FMU ([`plant_spec`][auvlab.fmu.parts.plant_spec]).
        controller: the path of a controller FMU, or an object with ``start`` and
            ``step`` ([`ControllerProtocol`][auvlab.fmu.master.ControllerProtocol]).
        scenario: the settings of both (start values of the FMUs' parameters).
        step: the communication step H (s): a divisor or a multiple of run.guidance_period.
        scheme: ``"jacobi"`` or ``"gauss-seidel"`` (module docstring).
        duration: simulated time (s); default the scenario's ``run.duration``.

    Returns the samples at every communication point until the duration, the controller's
    end (path end, or leaving the envelope of auvlab.model.envelope) or the coupled loop
    going unstable (the plant refuses a step, or a value is not finite), with the reason
    in ``stop_reason``: "duration", "controller ended the run" or "diverged" (then when
    and what in ``divergence``).
    """
    from fmpy.fmi1 import FMICallException

    T = scenario.run.guidance_period
    dur = scenario.run.duration if duration is None else float(duration)
    check_options(scheme, step, T, dur)
    n_steps = int(math.floor(dur / step + 1e-9))
    owned = not isinstance(controller, ControllerProtocol)
    if owned:
        ctrl: Any = FMUController(controller, scenario)  # type: ignore[arg-type]
    else:
        ctrl = controller
    plant_names = {v.name for v in _model_variables(plant_fmu) if v.causality == "parameter"}
    plant = FMUSlave(plant_fmu, _start_values(plant_fmu, scenario, plant_names), 0.0,
                     instance="plant")
    rows_t: list[float] = []
    rows: list[list[float]] = []
    wall = time.perf_counter()
    reason = "duration"
    divergence: str | None = None
    try:
        plant.exit_initialization()
        y = plant.get(PLANT_OUTPUTS)
        u = tuple(float(x) for x in ctrl.start(0.0, dict(zip(PLANT_OUTPUTS, y, strict=True))))
        plant.set(ACTUATORS, u)  # the accelerations follow the inputs (feedthrough)
        y = plant.get(PLANT_OUTPUTS)
        t = 0.0
        rows_t.append(t)
        rows.append([*y, *u])
        for _ in range(n_steps):
            measured = dict(zip(PLANT_OUTPUTS, y, strict=True))
            try:
                if scheme == "jacobi":
                    u_next = tuple(float(x) for x in ctrl.step(t, step, measured))
                    going = plant.do_step(t, step)      # with u_n held
                    plant.set(ACTUATORS, u_next)
                else:
                    u_next = tuple(float(x) for x in ctrl.step(t, step, measured))
                    plant.set(ACTUATORS, u_next)
                    going = plant.do_step(t, step)      # with u_{n+1} held
                y = plant.get(PLANT_OUTPUTS)
            except CoupledStopError as stop:
                if stop.divergence is None:
                    reason = "controller ended the run"
                else:
                    reason, divergence = "diverged", _describe(stop.divergence, scenario)
                break
            except FMICallException:
                reason = "diverged"
                divergence = (f"at t = {t + step:.6g} s the plant FMU refused the step "
                              "(its state left the envelope or became non-finite)")
                break
            bad = _first_non_finite({**dict(zip(PLANT_OUTPUTS, y, strict=True)),
                                     **dict(zip(ACTUATORS, u_next, strict=True))})
            if bad is not None:
                reason = "diverged"
                divergence = f"at t = {t + step:.6g} s: {bad} is not finite"
                break
            if not going:  # the plant's state left the envelope (outputs: that state)
                reason = "diverged"
                violation = state_violation(plant.get(STATE))
                divergence = (Divergence(plant.time, *violation).describe(scenario)
                              if violation else
                              f"the plant ended the run at t = {plant.time:.6g} s")
                break
            u = u_next
            t = t + step
            rows_t.append(t)
            rows.append([*y, *u])
    finally:
        plant.free()
        if owned:
            ctrl.close()
    seconds = time.perf_counter() - wall
    data = np.asarray(rows, dtype=float)
    names = [*PLANT_OUTPUTS, *ACTUATORS]
    signals = {n: data[:, i] for i, n in enumerate(names)}
    return CoupledRun(scheme, float(step), np.asarray(rows_t), signals, reason, seconds,
                      divergence)


def _first_non_finite(values: Mapping[str, float]) -> str | None:
    """The name of the first non-finite value, or None."""
    return next((name for name, v in values.items() if not math.isfinite(v)), None)


def common_samples(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices into ``a`` and ``b`` of the times they share (to 1e-9 s)."""
    _, ia, ib = np.intersect1d(np.round(a, 9), np.round(b, 9), return_indices=True)
    return ia, ib


def deviation(run: CoupledRun, reference: Trajectory,
              names: Sequence[str]) -> tuple[float, int]:
    """The largest absolute difference of the signals ``names`` between ``run`` and
    ``reference`` at their common times, and the number of common samples (inf if a
    signal is non-finite)."""
    ia, ib = common_samples(run.t, np.asarray(reference.t))
    if len(ia) == 0:
        return math.inf, 0
    worst = 0.0
    for n in names:
        d = np.abs(run.signals[n][ia] - np.asarray(reference[n])[ib])
        worst = max(worst, float(np.max(np.where(np.isnan(d), np.inf, d))))
    return worst, len(ia)


@dataclass(frozen=True)
class ErrorRow:
    """The coupling error of one (scheme, H): largest deviation of position (m) and
    attitude (rad) from the monolithic FMU and from the Python reference."""

    scheme: str
    step: float
    position_fmu: float
    attitude_fmu: float
    position_python: float
    attitude_python: float
    samples: int
    stop_reason: str
    seconds: float
    #: the coupled run's ``divergence`` (when ``stop_reason == "diverged"``)
    divergence: str | None = None

    @property
    def completed(self) -> bool:
        return self.stop_reason in ("duration", "controller ended the run")


@dataclass
class PartFMUs:
    """Built FMUs for a coupling study (paths)."""

    plant: Path
    controller: Path
    closed_loop: Path
    extra: dict[str, Path] = field(default_factory=dict)


def build_parts(scenario: Scenario, out_dir: str | Path, fmi_version: str = "2.0") -> PartFMUs:
    """Build the plant, controller and monolithic FMUs for ``scenario`` into ``out_dir``."""
    from auvlab.fmu.build import build_fmu
    from auvlab.fmu.closed_loop import closed_loop_spec
    from auvlab.fmu.parts import controller_spec, plant_spec

    out = Path(out_dir)
    return PartFMUs(build_fmu(plant_spec(scenario), out, fmi_version=fmi_version),
                    build_fmu(controller_spec(scenario), out, fmi_version=fmi_version),
                    build_fmu(closed_loop_spec(scenario), out, fmi_version=fmi_version))


def with_duration(scenario: Scenario, duration: float) -> Scenario:
    """``scenario`` with ``run.duration`` replaced."""
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError("--duration", duration, "a duration > 0 (s)")
    return dataclasses.replace(scenario, run=dataclasses.replace(scenario.run,
                                                                 duration=float(duration)))


def coupling_errors(fmus: PartFMUs, scenario: Scenario, steps: Sequence[float],
                    schemes: Sequence[str] = SCHEMES,
                    controller: str | Path | ControllerProtocol | None = None,
                    monolithic: Trajectory | None = None,
                    python: Trajectory | None = None) -> list[ErrorRow]:
    """The coupling error per (scheme, H) against the monolithic FMU and the Python
    reference ([`auvlab.model.loop.simulate`][auvlab.model.loop.simulate]) of
    ``scenario`` (both computed here unless given)."""
    from auvlab.fmu.cosim import run_fmu
    from auvlab.model.loop import simulate

    mono = monolithic if monolithic is not None else run_fmu(fmus.closed_loop, scenario)
    ref = python if python is not None else simulate(scenario)
    rows = []
    for scheme in schemes:
        for h in steps:
            ctrl = fmus.controller if controller is None else controller
            run = cosimulate(fmus.plant, ctrl, scenario, h, scheme)
            pf, n = deviation(run, mono, POSITION)
            af, _ = deviation(run, mono, ATTITUDE)
            pp, _ = deviation(run, ref, POSITION)
            ap, _ = deviation(run, ref, ATTITUDE)
            rows.append(ErrorRow(scheme, float(h), pf, af, pp, ap, n, run.stop_reason,
                                 run.seconds, run.divergence))
    return rows


def convergence_order(steps: Sequence[float], errors: Sequence[float]) -> float:
    """The least-squares slope of log(error) against log(H): the observed order p of
    error ~ C H^p."""
    h = np.log(np.asarray(steps, dtype=float))
    e = np.log(np.asarray(errors, dtype=float))
    if len(h) < 2 or not np.all(np.isfinite(e)):
        raise ParameterError("errors", list(errors), "at least two finite, positive errors")
    return float(np.polyfit(h, e, 1)[0])
