"""Plant and controller as separate FMUs (issue 10, item 5) and the co-simulation master.

What agreement to expect. The monolithic FMU evaluates the ADSMC laws (44)-(55) inside
every RK4 stage on the plant's own accelerations and actuator states. Coupled, each part
holds its inputs over the communication step H (zero-order hold): the controller sees the
pose, velocities and accelerations of t_n until t_n + H, the plant sees the actuator
values of t_n (Jacobi) or t_n + H (Gauss-Seidel). A held signal is off by
g(t) - g(t_n) = g'(t_n) (t - t_n) + O(H^2) inside the step, so the local defect is O(H^2)
per step and, for a stable loop on a fixed horizon, the global error is e(H) = C H +
O(H^2): first order, and it does not vanish at H = dt (the internal RK4 step), where the
laws see one sample of the accelerations per RK4 step instead of four. So the tests check
the order (e(H) / e(H/2) -> 2) and that the error extrapolated to H = 0 is zero to a
tolerance set by the O(H^2) term, not a fixed closeness at one H.

Measured on wave_mpc, 20 s (this file's scenario): Jacobi e = 0.99 / 1.97 / 3.94 mm at
H = 0.0025 / 0.005 / 0.01 s, Gauss-Seidel 1.16 / 2.31 / 4.88 mm; linear extrapolation to
H = 0 gives |e(0)| < 2e-5 m for both.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

from auvlab.errors import ParameterError  # noqa: E402
from auvlab.fmu.build import build_fmu  # noqa: E402
from auvlab.fmu.cosim import run_fmu  # noqa: E402
from auvlab.fmu.master import (  # noqa: E402
    POSITION,
    CoupledStopError,
    FMUController,
    FMUSlave,
    PartFMUs,
    build_parts,
    convergence_order,
    cosimulate,
    deviation,
    with_duration,
)
from auvlab.fmu.parts import (  # noqa: E402
    ACTUATORS,
    CONTROLLER_INPUTS,
    PLANT_OUTPUTS,
    controller_spec,
    plant_spec,
)
from auvlab.model.envelope import Divergence  # noqa: E402
from auvlab.settings.scenario import Scenario  # noqa: E402
from auvlab.studies.experiments import paper_scenario  # noqa: E402

SCENARIO = with_duration(paper_scenario("wave_mpc"), 20.0)
DT = SCENARIO.run.guidance_period / SCENARIO.run.substeps  # 0.01 s
FINE = (DT / 4, DT / 2, DT)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> PartFMUs:
    return build_parts(SCENARIO, tmp_path_factory.mktemp("parts"))


@pytest.fixture(scope="module")
def mono(fmus: PartFMUs):  # noqa: ANN201
    return run_fmu(fmus.closed_loop, SCENARIO)


@pytest.fixture(scope="module")
def fine_errors(fmus: PartFMUs, mono) -> dict[str, list[float]]:  # noqa: ANN001
    out = {}
    for scheme in ("jacobi", "gauss-seidel"):
        out[scheme] = [deviation(cosimulate(fmus.plant, fmus.controller, SCENARIO, h, scheme),
                                 mono, POSITION)[0] for h in FINE]
    return out


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("part", ["plant", "controller"])
def test_parts_build_without_warnings_and_validate(part: str, version: str,
                                                  tmp_path: Path) -> None:
    spec = plant_spec(SCENARIO) if part == "plant" else controller_spec(SCENARIO)
    path = build_fmu(spec, tmp_path, werror=True, fmi_version=version)
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    causal = {v.name: v.causality for v in md.modelVariables}
    inputs = ACTUATORS if part == "plant" else CONTROLLER_INPUTS
    outputs = PLANT_OUTPUTS if part == "plant" else ACTUATORS
    assert all(causal[n] == "input" for n in inputs)
    assert all(causal[n] == "output" for n in outputs)


def test_cli_builds_the_parts(tmp_path: Path) -> None:
    for part in ("plant", "controller"):
        proc = subprocess.run([sys.executable, "-m", "auvlab", "fmu", "build", "--part", part,
                               "--validate", "--out", str(tmp_path)],
                              capture_output=True, text=True, check=False)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert "no problems" in proc.stdout
    assert (tmp_path / "auvlab_plant.fmu").is_file()
    assert (tmp_path / "auvlab_controller.fmu").is_file()


def test_plant_accelerations_follow_its_inputs(fmus: PartFMUs) -> None:
    """Direct feedthrough: setting delta_s changes q_dot at once (no step), by the fin
    moment of (16); the pose does not change."""
    p = FMUSlave(fmus.plant)
    try:
        p.exit_initialization()
        before = dict(zip(PLANT_OUTPUTS, p.get(PLANT_OUTPUTS), strict=True))
        p.set(["delta_s"], [0.1])
        after = dict(zip(PLANT_OUTPUTS, p.get(PLANT_OUTPUTS), strict=True))
    finally:
        p.free()
    assert after["q_dot"] != before["q_dot"]
    assert abs(after["q_dot"] - before["q_dot"]) > 1e-3
    for n in ("xi", "eta", "zeta", "theta", "psi", "u_r", "q"):
        assert after[n] == before[n]


def test_coupling_error_is_first_order_and_vanishes_as_H_goes_to_0(
        fine_errors: dict[str, list[float]]) -> None:
    for scheme, e in fine_errors.items():
        # order 1: each halving of H halves the error
        for coarse, fine in zip(e[1:], e[:-1], strict=True):
            assert 1.8 < coarse / fine < 2.2, (scheme, e)
        assert 0.95 < convergence_order(FINE, e) < 1.05, (scheme, e)
        # no O(1) bias: linear extrapolation of e(H) = a + C H to H = 0 is ~0
        a = 2.0 * e[0] - e[1]
        assert abs(a) < 0.02 * e[0], (scheme, e, a)
        # at H = dt the error is millimetres over 20 s (C ~ 0.4-0.5 m/s)
        assert 1e-3 < e[-1] < 1e-2, (scheme, e)


def test_jacobi_and_gauss_seidel_differ_as_theory_says(fmus: PartFMUs, mono,  # noqa: ANN001
                                                       fine_errors: dict[str, list[float]]
                                                       ) -> None:
    """Same order, different error constants; the two coupled solutions differ from each
    other by O(H) (they converge to the same limit); at a long step Gauss-Seidel, whose
    loop has one hold delay less, is the more accurate."""
    j, g = fine_errors["jacobi"], fine_errors["gauss-seidel"]
    assert all(abs(a - b) > 0.05 * a for a, b in zip(j, g, strict=True))
    diffs = []
    for h in (DT / 2, DT):
        rj = cosimulate(fmus.plant, fmus.controller, SCENARIO, h, "jacobi")
        rg = cosimulate(fmus.plant, fmus.controller, SCENARIO, h, "gauss-seidel")
        diffs.append(max(float(np.max(np.abs(rj.signals[n] - rg.signals[n])))
                         for n in POSITION))
    assert 1.7 < diffs[1] / diffs[0] < 2.3, diffs
    long_j = deviation(cosimulate(fmus.plant, fmus.controller, SCENARIO, 0.5, "jacobi"),
                       mono, POSITION)[0]
    long_g = deviation(cosimulate(fmus.plant, fmus.controller, SCENARIO, 0.5, "gauss-seidel"),
                       mono, POSITION)[0]
    assert long_g < 0.5 * long_j, (long_j, long_g)


class WrappedController:
    """A learner's controller: the controller FMU driven by hand through fmpy's
    FMU2Slave, behind the master's protocol (start / step)."""

    def __init__(self, path: Path) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        from auvlab.fmu.cosim import start_values

        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.dir = extract(str(path))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier)
        self.params = start_values(SCENARIO)

    def _set_inputs(self, measured: dict[str, float]) -> None:
        self.fmu.setReal([self.vr[n] for n in CONTROLLER_INPUTS],
                         [measured[n] for n in CONTROLLER_INPUTS])

    def _outputs(self) -> tuple[float, float, float]:
        ds, dr, X = self.fmu.getReal([self.vr[n] for n in ACTUATORS])
        return ds, dr, X

    def start(self, t0: float, measured: dict[str, float]) -> tuple[float, float, float]:
        f = self.fmu
        f.instantiate()
        f.setupExperiment(startTime=t0)
        for name, value in self.params.items():
            kind = self.types[name]
            if kind == "Real":
                f.setReal([self.vr[name]], [float(value)])  # type: ignore[arg-type]
            elif kind == "Integer":
                f.setInteger([self.vr[name]], [int(value)])  # type: ignore[call-overload]
            else:
                f.setBoolean([self.vr[name]], [bool(value)])
        f.enterInitializationMode()
        self._set_inputs(measured)
        f.exitInitializationMode()
        return self._outputs()

    def step(self, t: float, h: float, measured: dict[str, float]) -> tuple[float, float, float]:
        self._set_inputs(measured)
        self.fmu.doStep(t, h)
        return self._outputs()


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel"])
def test_python_controller_wrapping_the_fmu_reproduces_it_exactly(fmus: PartFMUs,
                                                                  scheme: str) -> None:
    ref = cosimulate(fmus.plant, fmus.controller, SCENARIO, 0.05, scheme, duration=10.0)
    mine = WrappedController(fmus.controller)
    try:
        run = cosimulate(fmus.plant, mine, SCENARIO, 0.05, scheme, duration=10.0)
    finally:
        mine.fmu.terminate()
        mine.fmu.freeInstance()
    np.testing.assert_array_equal(run.t, ref.t)
    for n in ref.signals:
        np.testing.assert_array_equal(run.signals[n], ref.signals[n], err_msg=n)
    assert len(run.t) == 201


def test_fmi3_parts_give_the_fmi2_result(fmus: PartFMUs, tmp_path: Path) -> None:
    p3 = build_fmu(plant_spec(SCENARIO), tmp_path, fmi_version="3.0")
    c3 = build_fmu(controller_spec(SCENARIO), tmp_path, fmi_version="3.0")
    a = cosimulate(fmus.plant, fmus.controller, SCENARIO, 0.1, "gauss-seidel", duration=5.0)
    b = cosimulate(p3, c3, SCENARIO, 0.1, "gauss-seidel", duration=5.0)
    for n in POSITION:
        np.testing.assert_array_equal(a.signals[n], b.signals[n])


#: The closed loop's envelope as the issue states it, written out independently.
BOUND = {"u_r": 10.0, "v_r": 10.0, "w_r": 10.0, "q": 10.0, "r": 10.0, "theta": math.pi / 2}
TEXT = re.compile(r"^(?P<sig>\w+) = (?P<val>\S+) \S* ?at t = (?P<t>\S+) s: .+ left "
                  r"the envelope \(.+\); likely setting: (?P<setting>[\w.]+) \(.+\)$")


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel"])
def test_a_coupled_run_that_leaves_the_envelope_is_diverged_with_details(
        fmus: PartFMUs, scheme: str) -> None:
    """A coarse RK4 step (dt = 1 s) sends the plant's surge out of the envelope: the plant
    FMU ends the run at that RK4 step (closed_loop_parts.h, envelope.h), and the master
    says "diverged" with the details apart, as the closed loop does."""
    sc = Scenario().with_changes(run={"guidance_period": 10.0},
                                 guidance={"mpc": {"T1": 10.5, "T2": 10.5}})
    run = cosimulate(fmus.plant, fmus.controller, sc, 10.0, scheme)
    assert run.stop_reason == "diverged"
    assert run.divergence is not None and "\n" not in run.divergence
    m = TEXT.match(run.divergence)
    assert m, run.divergence
    sig, value, t = m["sig"], float(m["val"]), float(m["t"])
    assert abs(value) > BOUND[sig] and math.isfinite(value)
    assert run.t[-1] < t <= run.t[-1] + 10.0  # in the step after the last sample
    assert m["setting"] == "run.guidance_period"
    for name, bound in BOUND.items():  # the samples kept are inside
        assert np.all(np.abs(run.signals[name]) < bound), name
    meta = run.trajectory().meta
    assert meta["stop_reason"] == "diverged" and meta["divergence"] == run.divergence


def test_the_controller_ends_the_run_when_a_position_error_leaves_the_envelope(
        fmus: PartFMUs) -> None:
    """Measured 2 km off the path, the controller FMU ends the run (not at the path end)
    and its wrapper reports the position error beyond the 1 km bound."""
    ctrl = FMUController(fmus.controller, SCENARIO)
    ini = SCENARIO.initial
    measured = {n: 0.0 for n in CONTROLLER_INPUTS}
    measured.update(xi=ini.xi, eta=ini.eta, zeta=ini.zeta, psi=ini.psi, u_r=1.0)
    try:
        ctrl.start(0.0, measured)
        ctrl.step(0.0, 0.1, measured)  # inside: the run goes on
        far = {**measured, "eta": ini.eta + 2000.0}
        with pytest.raises(CoupledStopError) as stop:
            ctrl.step(0.1, 0.1, far)
    finally:
        ctrl.close()
    div = stop.value.divergence
    assert isinstance(div, Divergence)
    assert div.signal in ("x_e", "y_e") and abs(div.value) > 1000.0
    assert div.time == pytest.approx(0.2)


def test_bad_options_name_the_field(fmus: PartFMUs) -> None:
    cases = [({"scheme": "gauss"}, "--scheme"), ({"step": 0.0}, "--step"),
             ({"step": -0.1}, "--step"), ({"step": math.nan}, "--step"),
             ({"step": 0.03}, "--step"), ({"step": 50.0}, "--step")]
    for kwargs, field in cases:
        args = {"scheme": "jacobi", "step": 0.1, **kwargs}
        with pytest.raises(ParameterError) as exc:
            cosimulate(fmus.plant, fmus.controller, SCENARIO, args["step"], args["scheme"])
        assert exc.value.field == field, (kwargs, exc.value)
    with pytest.raises(ParameterError) as exc:
        cosimulate(fmus.plant, fmus.plant, SCENARIO, 0.1)  # not a controller
    assert exc.value.field == "controller" and "missing" in str(exc.value)
    with pytest.raises(ParameterError) as exc:
        with_duration(SCENARIO, -1.0)
    assert exc.value.field == "--duration"


def test_cli_cosim_parts_prints_the_table_and_refuses_bad_steps(tmp_path: Path) -> None:
    base = [sys.executable, "-m", "auvlab", "fmu", "cosim", "--parts", "--out", str(tmp_path),
            "--duration", "5"]
    proc = subprocess.run(base + ["--step", "0.1", "--scheme", "jacobi"], capture_output=True,
                          text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "jacobi" in proc.stdout and "duration" in proc.stdout
    proc = subprocess.run(base + ["--step", "0.03"], capture_output=True, text=True,
                          check=False)
    assert proc.returncode != 0
    assert "--step" in proc.stdout + proc.stderr
