"""The closed-loop FMU (fmu/closed_loop.c) against the Python reference
(auvlab.model.loop.simulate): every signal of the six paper cases and of variants that
exercise the other code paths, within the tolerances of auvlab.fmu.cosim.TOLERANCES
(positions 1e-6 m over the whole run); plus the FMU's behaviour as an FMU: validation,
independent instances, reset, FMU state, refused parameters and steps."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fixtures.fmu_slave import LoggedSlave  # noqa: E402
from fmpy import extract  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import fmi2Terminated  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from auvlab.errors import ParameterError  # noqa: E402
from auvlab.fmu import build_fmu  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402
from auvlab.fmu.cosim import (  # noqa: E402
    TOLERANCES,
    compare,
    cosim_case,
    fmu_capacities,
    run_fmu,
    start_values,
)
from auvlab.model.loop import simulate  # noqa: E402
from auvlab.settings.scenario import Scenario  # noqa: E402
from auvlab.studies.experiments import PAPER_CASES, paper_scenario  # noqa: E402

POSITIONS = ("xi", "eta", "zeta", "x_e", "y_e", "z_e", "xi_P", "eta_P", "zeta_P")
WATCH = ("xi", "eta", "zeta", "psi", "delta_r", "X_tau")


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmu(closed_loop_spec(), tmp_path_factory.mktemp("cl"), werror=True)


@pytest.fixture(scope="module")
def unzipped(fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(fmu_path), str(tmp_path_factory.mktemp("cl_unzip")))


def _assert_matches(ref, traj) -> None:  # noqa: ANN001
    assert len(traj) == len(ref), (len(traj), len(ref))
    devs = compare(ref, traj)
    bad = [d for d in devs if not d.ok]
    assert not bad, bad
    for d in devs:
        if d.name in POSITIONS:
            assert d.worst <= 1e-6


def test_validate_fmu_finds_no_problem(fmu_path: Path) -> None:
    assert validate_fmu(str(fmu_path)) == []


def test_every_trajectory_signal_is_an_output(fmu_path: Path) -> None:
    from fmpy import read_model_description

    from auvlab.results.trajectory import SIGNALS

    md = read_model_description(str(fmu_path))
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert set(SIGNALS) - {"t"} <= outputs
    byname = {v.name: v for v in md.modelVariables}
    assert byname["xi"].unit == "m" and byname["n_p"].unit == "rpm"
    Np = byname["guidance.mpc.Np"]
    assert Np.type == "Integer" and int(Np.start) == 6
    assert float(md.defaultExperiment.stepSize) == pytest.approx(0.1)


@pytest.mark.slow
@pytest.mark.parametrize("case", PAPER_CASES)
def test_paper_cases_match_the_python_reference(case: str, fmu_path: Path,
                                                tmp_path: Path) -> None:
    r = cosim_case(case, tmp_path, fmu_path=fmu_path)
    _assert_matches(r.reference, r.fmu)
    assert r.reference.meta["stop_reason"] == "path end"
    assert r.fmu.t[-1] == pytest.approx(r.reference.meta["final_time"])
    names = {p.name for p in r.files}
    assert {f"{case}_ref.csv", f"{case}_ref.opt", f"{case}.fmu"} <= names
    csv = next(p for p in r.files if p.suffix == ".csv")
    header = csv.read_text().splitlines()[0]
    assert header.startswith('"time","xi","eta"')


VARIANTS = {
    "irregular_finite_depth": dict(
        waves={"kind": "irregular", "spectrum": "jonswap", "components": 30, "seed": 3,
               "water_depth": 20.0, "height": 1.5},
        guidance={"law": "mpc"}),
    "nominal_plant_scaled": dict(plant={"model": "nominal", "hydro_scale": 1.2},
                                 guidance={"law": "los", "los": {"lookahead": 8.0}}),
    "hold_last_move_long_horizon": dict(
        guidance={"law": "mpc", "mpc": {"Nc": 4, "Np": 10, "hold_last_move": True,
                                        "Delta_L": 0.3, "stability_constraints": False}}),
    "regular_finite_depth_surge_given": dict(
        waves={"kind": "regular", "water_depth": 12.0, "period": 5.0},
        initial={"surge": 0.8, "yaw_rate": 0.02},
        run={"substeps": 7, "u_rd": 1.2}),
    "other_path_no_stop": dict(
        path={"waypoints": ((0.0, 0.0, 4.0), (10.0, -15.0, 6.0), (30.0, -20.0, 5.0),
                            (45.0, -40.0, 3.0))},
        run={"stop_at_path_end": False, "duration": 30.0}),
}


@pytest.mark.slow
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_variants_match_the_python_reference(variant: str, fmu_path: Path) -> None:
    changes = dict(VARIANTS[variant])
    run = {"duration": 40.0, **changes.pop("run", {})}
    sc = Scenario(name=variant).with_changes(run=run, **changes)
    ref = simulate(sc)
    traj = run_fmu(fmu_path, sc)
    _assert_matches(ref, traj)


def test_start_values_and_capacities(fmu_path: Path) -> None:
    assert fmu_capacities(fmu_path) == (16, 64)
    sv = start_values(paper_scenario("wave_los2"), 16, 64)
    assert sv["guidance.law"] == 1 and sv["guidance.los.lookahead"] == 15.0
    assert sv["wave_components.n"] == 1 and sv["wave_components.amplitude[0]"] == 0.5
    assert sv["path.n"] == 6 and sv["path.xi[5]"] == 100.0
    many = Scenario().with_changes(waves={"kind": "irregular", "components": 100})
    with pytest.raises(ParameterError, match="waves.components"):
        start_values(many, 16, 64)


def _slave_values(sc: Scenario) -> dict[str, object]:
    return start_values(sc, 16, 64)


def test_two_instances_in_one_process_are_independent(unzipped: str) -> None:
    sa, sb = paper_scenario("still_mpc"), paper_scenario("wave_los1")
    solo = {}
    for key, sc in (("a", sa), ("b", sb)):
        s = LoggedSlave(unzipped, key)
        s.initialize(_slave_values(sc))
        solo[key] = s.run(300, 0.1, WATCH)
        s.close()
    a, b = LoggedSlave(unzipped, "a"), LoggedSlave(unzipped, "b")
    a.initialize(_slave_values(sa))
    b.initialize(_slave_values(sb))
    rows_a, rows_b = [], []
    for _ in range(300):
        a.step(0.1)
        b.step(0.1)
        rows_a.append(a.get(*WATCH))
        rows_b.append(b.get(*WATCH))
    np.testing.assert_array_equal(np.array(rows_a), solo["a"])
    np.testing.assert_array_equal(np.array(rows_b), solo["b"])
    a.close()
    b.close()


def test_reset_then_rerun_gives_the_same_result(unzipped: str) -> None:
    values = _slave_values(paper_scenario("wave_mpc"))
    s = LoggedSlave(unzipped)
    s.initialize(values)
    first = s.run(400, 0.1, WATCH)
    s.fmu.terminate()
    s.fmu.reset()
    s.initialize(values)
    np.testing.assert_array_equal(s.run(400, 0.1, WATCH), first)
    s.close()


def test_fmu_state_round_trip_mid_run(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize(_slave_values(paper_scenario("wave_mpc")))
    s.run(250, 0.1, WATCH)
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)
    t_saved = s.time
    ahead = s.run(300, 0.2, WATCH)  # communication steps of 2 T
    s.fmu.setFMUstate(state)
    s.time = t_saved
    np.testing.assert_array_equal(s.run(300, 0.2, WATCH), ahead)
    other = LoggedSlave(unzipped, "other")  # a fresh instance continues from the bytes
    other.initialize(_slave_values(paper_scenario("still_los1")))
    st2 = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(st2)
    other.time = t_saved
    np.testing.assert_array_equal(other.run(300, 0.2, WATCH), ahead)
    s.fmu.freeFMUstate(state)
    other.fmu.freeFMUstate(st2)
    s.close()
    other.close()


@pytest.mark.parametrize("name, value, text", [
    ("guidance.mpc.Np", -1, "parameter guidance.mpc.Np = -1 is not allowed"),
    ("guidance.mpc.Nc", 20, "parameter guidance.mpc.Nc = 20 is not allowed"),
    ("path.xi[2]", math.nan, "parameter path.xi[2] = nan is not allowed"),
    ("path.n", 1, "parameter path.n = 1 is not allowed"),
    ("run.guidance_period", 0.0, "parameter run.guidance_period = 0 is not allowed"),
    ("vehicle.M_uuds", 0.0, "parameter vehicle.M_uuds = 0 is not allowed"),
    ("wave_components.omega[0]", -1.0,
     "parameter wave_components.omega[0] = -1 is not allowed"),
    ("gains.k1", -0.6, "parameter gains.k1 = -0.6 is not allowed"),
    ("guidance.law", 7, "parameter guidance.law = 7 is not allowed"),
])
def test_bad_parameters_fail_initialisation_with_a_message(unzipped: str, name: str,
                                                           value: float, text: str) -> None:
    values = _slave_values(paper_scenario("wave_mpc"))
    values[name] = value
    s = LoggedSlave(unzipped)
    with pytest.raises(FMICallException) as exc:
        s.initialize(values)
    assert exc.value.status == 3  # fmi2Error
    assert any(text in m for m in s.errors()), s.messages
    s.fmu.freeInstance()


#: A logger callback that lives as long as the process (see _repair_fmpy_logger_proxy).
_LASTING_LOGGER: list[object] = []


def _repair_fmpy_logger_proxy() -> None:
    """fmpy.simulate_fmu(logger=...) points fmpy's native logger proxy (fmpy/logging, one
    target for the whole process) at a ctypes callback that is freed when simulate_fmu
    returns; every later FMU message through fmpy's default callbacks then jumps into
    freed memory, a segfault in whichever test logs next (seen in lesson 09's checker).
    Point the proxy back at a callback kept alive here, fmpy's own printLogMessage."""
    from ctypes import byref

    from fmpy.fmi1 import printLogMessage
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(printLogMessage)
    _LASTING_LOGGER.append(callbacks)
    addLoggerProxy(byref(callbacks))


def test_bad_parameter_through_simulate_fmu(fmu_path: Path) -> None:
    messages: list[bytes] = []
    try:
        with pytest.raises(FMICallException):
            fmpy.simulate_fmu(str(fmu_path), start_values={"guidance.mpc.Np": -3},
                              logger=lambda env, name, status, cat, msg: messages.append(msg))
    finally:
        _repair_fmpy_logger_proxy()
    assert any(b"guidance.mpc.Np = -3" in m for m in messages)


def test_any_step_is_accepted_and_a_step_of_zero_is_refused(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    s.step(0.3)
    s.step(0.15)  # not a multiple of T: integrated with a partial RK4 substep
    for h in (0.0, -0.1, math.nan):
        with pytest.raises(FMICallException) as exc:
            s.fmu.doStep(currentCommunicationPoint=s.time, communicationStepSize=h)
        assert exc.value.status == 3
    assert sum("must be a finite number > 0" in m for m in s.errors()) == 3
    s.step(0.05)  # refused steps changed nothing
    assert s.fmu.getRealStatus(fmpy.fmi2.fmi2LastSuccessfulTime) == pytest.approx(0.5)
    s.fmu.freeInstance()


def test_the_run_ends_at_the_path_end(unzipped: str) -> None:
    sc = paper_scenario("still_los2")
    ref = simulate(sc)
    s = LoggedSlave(unzipped)
    s.initialize(_slave_values(sc))
    n = 0
    with pytest.raises(FMICallException) as exc:
        while n < 3000:
            s.step(0.1)
            n += 1
    assert exc.value.status == 2  # fmi2Discard
    assert s.fmu.getBooleanStatus(fmi2Terminated)
    assert n * 0.1 == pytest.approx(ref.meta["final_time"])  # the last accepted step
    assert s.get("xi")[0] == pytest.approx(ref["xi"][-1], abs=1e-9)
    # after the path-end fmi2Discard a further step is an error, not another Discard
    with pytest.raises(FMICallException) as exc:
        s.fmu.doStep(currentCommunicationPoint=n * 0.1, communicationStepSize=0.1)
    assert exc.value.status == 3
    assert any("the run already ended" in m for m in s.errors())
    s.fmu.terminate()
    s.fmu.freeInstance()


def test_cli_cosim_one_case(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from auvlab.cli import main

    assert main(["fmu", "cosim", "--case", "still_los1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "still_los1: OK" in out and "worst |dev|" in out
    assert list(tmp_path.rglob("still_los1_ref.csv"))
    assert main(["fmu", "build", "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "b" / "auvlab_closed_loop.fmu").is_file()


def test_tolerances_cover_every_signal() -> None:
    from auvlab.results.trajectory import SIGNALS

    assert set(SIGNALS) == set(TOLERANCES)
