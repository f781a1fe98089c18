"""The generic FMI 2.0 co-simulation layer (fmu/fmi2_cs.c), proved on the
damped driven oscillator core: schema/validation, simulation against a Python RK4 of the
same equations, independent instances, reset, FMU state get/set and serialisation,
refused bad parameters and bad communication steps with logged messages."""

from __future__ import annotations

import ctypes
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fixtures.fmu_slave import LoggedSlave  # noqa: E402
from fixtures.oscillator import build_oscillator, oscillator_spec  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import fmi2Terminated  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from auvlab.errors import ParameterError  # noqa: E402
from auvlab.fmu import build_fmu, expand, model_description, sources_dir  # noqa: E402
from auvlab.fmu.build import internal_step  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402
from auvlab.fmu.spec import ModelSpec, Variable  # noqa: E402

H = 0.01
XV = ("x", "v")


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # werror: the C sources must compile without a single -Wall -Wextra warning
    return build_oscillator(tmp_path_factory.mktemp("osc"), h=H, stop_time=5.0, werror=True)


@pytest.fixture(scope="module")
def unzipped(fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(fmu_path), str(tmp_path_factory.mktemp("osc_unzip")))


def python_oscillator(n: int, h: float = H, m: float = 1.0, c: float = 0.4, k: float = 4.0,
                      x0: float = 1.0, v0: float = 0.0, F_amp: float = 0.5, omega: float = 1.3,
                      n_sub: int = 2, F_in: float = 0.0) -> np.ndarray:
    """The same RK4 as oscillator.c, in Python (same operation order)."""

    def rhs(t: float, x: float, v: float) -> tuple[float, float]:
        f = F_amp * math.sin(omega * t) + F_in
        return v, (f - c * v - k * x) / m

    x, v = x0, v0
    dt = h / n_sub
    rows = []
    for step in range(n):
        t = step * h
        for j in range(n_sub):
            tj = t + j * dt
            k1x, k1v = rhs(tj, x, v)
            k2x, k2v = rhs(tj + 0.5 * dt, x + 0.5 * dt * k1x, v + 0.5 * dt * k1v)
            k3x, k3v = rhs(tj + 0.5 * dt, x + 0.5 * dt * k2x, v + 0.5 * dt * k2v)
            k4x, k4v = rhs(tj + dt, x + dt * k3x, v + dt * k3v)
            x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        rows.append((x, v))
    return np.array(rows)


# ------------------------------------------------------------------ the archive -----
def test_validate_fmu_finds_no_problem(fmu_path: Path) -> None:
    assert validate_fmu(str(fmu_path)) == []


def test_archive_layout(fmu_path: Path) -> None:
    with zipfile.ZipFile(fmu_path) as zf:
        names = set(zf.namelist())
    assert "modelDescription.xml" in names
    assert "binaries/linux64/auvlab_oscillator.so" in names
    for f in ("fmi2_cs.c", "model_api.h", "oscillator.c", "model_vars.h", "fmi2Functions.h",
              "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"):
        assert f"sources/{f}" in names


def test_model_description_content(fmu_path: Path) -> None:
    md = read_model_description(str(fmu_path))
    assert md.fmiVersion == "2.0"
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize
    files = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert set(files) == {"fmi2_cs.c", "fmu_core.c", "oscillator.c"}
    assert float(md.defaultExperiment.stepSize) == pytest.approx(H)
    assert float(md.defaultExperiment.stopTime) == pytest.approx(5.0)
    byname = {v.name: v for v in md.modelVariables}
    assert byname["m"].unit == "kg" and byname["m"].causality == "parameter"
    assert byname["m"].variability == "fixed" and float(byname["m"].start) == 1.0
    assert byname["x"].causality == "output" and byname["x"].description == "position"
    assert byname["F_in"].causality == "input"
    assert byname["n_sub"].type == "Integer" and byname["use_input"].type == "Boolean"
    units = {u.name for u in md.unitDefinitions}
    assert {"kg", "m", "m/s", "N", "J", "s"} <= units
    # value references = positions in the Python table
    for s in expand(oscillator_spec()):
        assert byname[s.name].valueReference == s.value_reference


def test_rebuild_is_reproducible(fmu_path: Path, tmp_path: Path) -> None:
    again = build_oscillator(tmp_path, h=H, stop_time=5.0)
    assert read_model_description(str(again)).guid == read_model_description(str(fmu_path)).guid


def test_table_errors_name_the_field() -> None:
    bad = ModelSpec("x", "", ("oscillator.c",), (Variable("p", causality="parameter",
                                                          variability="fixed"),))
    with pytest.raises(ParameterError, match="start"):
        expand(bad)
    bad = ModelSpec("x", "", (), (Variable("y", unit="furlong"),))
    with pytest.raises(ParameterError, match="unit"):
        model_description(bad, "{}", [])


# what fmpy reads back from the one writer, FMI 2.0 and 3.0: every variable as the table
# says, checked against the table itself (not against a captured file)
_FMPY_TYPE = {"2.0": {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean"},
              "3.0": {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}}


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("make_spec", [oscillator_spec, closed_loop_spec],
                         ids=["oscillator", "closed_loop"])
def test_model_description_declares_every_variable_of_the_table(
        version: str, make_spec: object, tmp_path: Path) -> None:
    spec = make_spec()  # type: ignore[operator]
    sources = ["fmu_core.c", "model_api.h", "oscillator.c"]
    xml = model_description(spec, "{token}", sources, version)
    (tmp_path / "modelDescription.xml").write_text(xml)
    md = read_model_description(str(tmp_path), validate=True)  # against the FMI schema
    assert md.fmiVersion == version and md.guid == "{token}"
    scalars = expand(spec)
    byname = {v.name: v for v in md.modelVariables}
    assert len(byname) == len(scalars) + (version == "3.0")
    for s in scalars:
        v = byname[s.name]
        assert v.valueReference == s.value_reference
        assert v.type == _FMPY_TYPE[version][s.type]
        assert (v.causality, v.variability) == (s.causality, s.variability)
        assert v.description == (s.description or None)
        assert v.unit == s.unit
        if s.initial is not None and s.causality != "output":
            assert v.initial == s.initial
        if s.start is None:
            assert v.start is None
        elif s.type == "Boolean":
            assert v.start == ("true" if s.start else "false")
        else:
            assert float(v.start) == float(s.start)  # exact: repr round-trips
        for bound in ("min", "max"):
            want = getattr(s, bound)
            got = getattr(v, bound)
            assert (got is None) if want is None else float(got) == float(want)
    outputs = [s.name for s in scalars if s.causality == "output"]
    assert [u.variable.name for u in md.outputs] == outputs
    initial = [s.name for s in scalars if s.causality in ("output", "calculatedParameter")]
    assert [u.variable.name for u in md.initialUnknowns] == initial
    if version == "3.0":
        t = byname["time"]
        assert (t.causality, t.valueReference) == ("independent", len(scalars))
        assert float(md.coSimulation.fixedInternalStepSize) == internal_step(spec)
        assert not md.buildConfigurations  # 3.0: listed in buildDescription.xml
    else:
        assert md.coSimulation.canGetAndSetFMUstate
        files = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
        assert files == ["fmu_core.c", "oscillator.c"]


def test_internal_step_is_run_T_for_the_closed_loop_and_h_for_the_oscillator() -> None:
    assert internal_step(closed_loop_spec()) == 0.1  # the paper's guidance period T
    assert internal_step(oscillator_spec(h=0.02)) == 0.02


# ------------------------------------------------------------------ simulation ------
def test_simulate_fmu_matches_python_rk4(fmu_path: Path) -> None:
    res = fmpy.simulate_fmu(str(fmu_path), output_interval=H, stop_time=5.0)
    ref = python_oscillator(500)
    assert len(res) == 501
    assert res["time"][-1] == pytest.approx(5.0)
    np.testing.assert_allclose(res["x"][1:], ref[:, 0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(res["v"][1:], ref[:, 1], rtol=0, atol=1e-13)
    assert res["steps"][-1] == 500
    # coarser communication (a multiple of h) gives the same samples
    coarse = fmpy.simulate_fmu(str(fmu_path), output_interval=5 * H, stop_time=5.0)
    np.testing.assert_array_equal(coarse["x"], res["x"][::5])


def test_input_and_parameters_through_fmpy(fmu_path: Path) -> None:
    res = fmpy.simulate_fmu(str(fmu_path), output_interval=H, stop_time=1.0,
                            start_values={"k": 9.0, "x0": -0.5, "n_sub": 3, "F_in": 0.25})
    ref = python_oscillator(100, k=9.0, x0=-0.5, n_sub=3, F_in=0.25)
    np.testing.assert_allclose(res["x"][1:], ref[:, 0], rtol=0, atol=1e-13)
    off = fmpy.simulate_fmu(str(fmu_path), output_interval=H, stop_time=1.0,
                            start_values={"F_in": 0.25, "use_input": False})
    np.testing.assert_allclose(off["x"][1:], python_oscillator(100)[:, 0], rtol=0, atol=1e-13)


def test_two_instances_are_independent(unzipped: str) -> None:
    a, b = LoggedSlave(unzipped, "a"), LoggedSlave(unzipped, "b")
    a.initialize()
    b.initialize({"k": 9.0, "x0": 2.0})
    rows_a, rows_b = [], []
    for step in range(200):  # interleaved
        t = step * H
        a.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        b.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        rows_a.append(a.get("x", "v"))
        rows_b.append(b.get("x", "v"))
    np.testing.assert_allclose(rows_a, python_oscillator(200), rtol=0, atol=1e-13)
    np.testing.assert_allclose(rows_b, python_oscillator(200, k=9.0, x0=2.0), rtol=0,
                               atol=1e-13)
    a.close(strict=True)
    b.close(strict=True)


def test_reset_then_rerun_gives_the_same_result(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize({"c": 0.1})
    first = s.run(150, H, XV)
    s.fmu.terminate()
    s.fmu.reset()
    s.initialize({"c": 0.1})
    second = s.run(150, H, XV)
    np.testing.assert_array_equal(first, second)
    s.fmu.reset()  # parameters back at their start values after a reset
    s.initialize()
    np.testing.assert_allclose(s.run(10, H, XV), python_oscillator(10), rtol=0, atol=1e-13)
    s.close(strict=True)


def test_fmu_state_get_set_and_serialise_round_trip(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    s.run(100, H, XV)
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)
    after = s.run(100, H, XV, t0=100 * H)
    s.fmu.setFMUstate(state)
    np.testing.assert_array_equal(s.run(100, H, XV, t0=100 * H), after)
    restored = s.fmu.deSerializeFMUstate(blob)
    s.fmu.setFMUstate(restored)
    assert s.fmu.getReal([s.vr["x"]]) == pytest.approx(python_oscillator(100)[-1, 0], abs=0)
    np.testing.assert_array_equal(s.run(100, H, XV, t0=100 * H), after)
    assert s.fmu.getInteger([s.vr["steps"]]) == [200]
    s.fmu.freeFMUstate(state)
    s.fmu.freeFMUstate(restored)
    # a corrupted blob is refused with a message, not a crash
    bad = bytearray(blob)
    bad[3] ^= 0xFF
    with pytest.raises(FMICallException):
        s.fmu.deSerializeFMUstate(bytes(bad))
    assert any("not a state of this FMU" in m for _, _, m in s.messages)
    s.close(strict=True)


def test_state_from_another_instance(unzipped: str) -> None:
    a, b = LoggedSlave(unzipped, "a"), LoggedSlave(unzipped, "b")
    a.initialize()
    a.run(50, H, XV)
    st = a.fmu.getFMUstate()
    b.initialize({"k": 100.0})
    b.fmu.setFMUstate(st)  # b continues a's run
    np.testing.assert_array_equal(b.run(20, H, XV, t0=50 * H), a.run(20, H, XV, t0=50 * H))
    a.fmu.freeFMUstate(st)
    a.close(strict=True)
    b.close(strict=True)


# ------------------------------------------------------------------ errors ----------
@pytest.mark.parametrize("param, value, text", [
    ("m", -1.0, "parameter m = -1 must be > 0"),
    ("x0", math.nan, "parameter x0 = nan is not a finite number"),
    ("h", 0.0, "parameter h = 0 must be > 0"),
    ("n_sub", 0, "parameter n_sub = 0 must be in [1, 1000]"),
])
def test_bad_parameter_fails_initialisation_with_a_message(unzipped: str, param: str,
                                                            value: float, text: str) -> None:
    s = LoggedSlave(unzipped)
    with pytest.raises(FMICallException) as exc:
        s.initialize({param: value})
    assert exc.value.status == 3  # fmi2Error
    errors = [m for st, cat, m in s.messages if st == 3 and cat == "logStatusError"]
    assert any(text in m for m in errors), s.messages
    s.fmu.reset()  # the instance is usable again after a reset
    s.initialize()
    s.run(2, H, XV)
    s.close(strict=True)


def test_any_step_size_is_accepted_and_off_grid_points_are_partial_rk4(unzipped: str) -> None:
    # 0.0125 is a multiple neither of h = 0.01 nor of the RK4 substep 0.005: the point
    # 0.0425 is reached by a partial RK4 step (committed: the oscillator has an input)
    s = LoggedSlave(unzipped)
    s.initialize()
    s.run(3, H, XV)
    s.fmu.doStep(currentCommunicationPoint=3 * H, communicationStepSize=0.0125)
    x = s.fmu.getReal([s.vr["x"]])[0]
    fine = python_oscillator(425, h=1e-4, n_sub=1)[-1, 0]  # t = 0.0425, tiny steps
    assert abs(x - fine) < 1e-9
    s.fmu.doStep(currentCommunicationPoint=0.0425, communicationStepSize=0.0075)
    assert s.fmu.getReal([s.vr["x"]])[0] == pytest.approx(python_oscillator(5)[-1, 0],
                                                         abs=1e-9)
    assert s.fmu.getInteger([s.vr["steps"]]) == [5]
    s.fmu.freeInstance()


@pytest.mark.parametrize("h", [0.0, -0.01, math.nan, math.inf])
def test_a_step_that_is_not_finite_and_positive_is_refused(unzipped: str, h: float) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    with pytest.raises(FMICallException) as exc:
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
    assert exc.value.status == 3
    assert any("must be a finite number > 0" in m for _, _, m in s.messages)
    s.run(2, H, XV)  # nothing changed: the instance steps on
    s.fmu.freeInstance()


def test_simulate_fmu_with_any_output_interval(fmu_path: Path) -> None:
    res = fmpy.simulate_fmu(str(fmu_path), output_interval=0.015, stop_time=0.1)
    assert res["time"][-1] == pytest.approx(0.1)
    assert res["x"][-1] == pytest.approx(python_oscillator(10)[-1, 0], abs=1e-9)


def test_step_from_the_wrong_time_is_refused(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    with pytest.raises(FMICallException):
        s.fmu.doStep(currentCommunicationPoint=0.5, communicationStepSize=H)
    assert any("is not the FMU's time" in m for _, _, m in s.messages)
    s.fmu.freeInstance()


def test_setting_outputs_and_fixed_parameters_late_is_refused(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    with pytest.raises(FMICallException):
        s.fmu.setReal([s.vr["x"]], [1.0])
    s.initialize()
    with pytest.raises(FMICallException):
        s.fmu.setReal([s.vr["k"]], [1.0])
    s.fmu.setReal([s.vr["F_in"]], [1.0])  # inputs may change between steps
    with pytest.raises(FMICallException):
        s.fmu.getReal([9999])
    msgs = " | ".join(m for _, _, m in s.messages)
    assert "'x' cannot be set" in msgs and "'k' cannot be set" in msgs
    assert "9999 is not the value reference" in msgs
    s.close(strict=True)


def test_wrong_guid_is_refused(unzipped: str) -> None:
    with pytest.raises(Exception, match="Failed to instantiate"):
        LoggedSlave(unzipped, guid="{00000000-0000-0000-0000-000000000000}")


def test_unsupported_functions_return_errors_not_crashes(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    lib = s.fmu.dll
    comp = s.fmu.component
    vr = (ctypes.c_uint * 1)(s.vr["x"])
    val = (ctypes.c_double * 1)(0.0)
    order = (ctypes.c_int * 1)(1)
    lib.fmi2GetDirectionalDerivative.restype = ctypes.c_int
    assert lib.fmi2GetDirectionalDerivative(comp, vr, ctypes.c_size_t(1), vr,
                                            ctypes.c_size_t(1), val, val) == 3
    assert lib.fmi2SetRealInputDerivatives(comp, vr, ctypes.c_size_t(1), order, val) == 3
    assert lib.fmi2GetRealOutputDerivatives(comp, vr, ctypes.c_size_t(1), order, val) == 3
    assert lib.fmi2CancelStep(comp) == 3
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False or \
        s.fmu.getBooleanStatus(fmi2Terminated) == 0
    lib.fmi2GetVersion.restype = ctypes.c_char_p
    assert lib.fmi2GetVersion() == b"2.0"
    lib.fmi2GetTypesPlatform.restype = ctypes.c_char_p
    assert lib.fmi2GetTypesPlatform() == b"default"
    s.close(strict=True)


def test_debug_logging_traces_calls(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.fmu.setDebugLogging(True, ["logCalls"])
    s.initialize()
    s.run(1, H, XV)
    assert any(cat == "logCalls" and "fmi2DoStep" in m for _, cat, m in s.messages)
    with pytest.raises(FMICallException):
        s.fmu.setDebugLogging(True, ["noSuchCategory"])
    s.close(strict=True)


def _exit_code(argv: list[str]) -> object:
    """main()'s exit code, whether argparse's exit is raised or returned."""
    from auvlab.cli import main

    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def test_cli_offers_the_closed_loop_and_its_parts_only(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert _exit_code(["fmu", "build", "--help"]) == 0
    text = capsys.readouterr().out
    assert "{closed-loop,plant,controller}" in text
    assert "--model" not in text and "oscillator" not in text
    # the test model is no longer offered
    assert _exit_code(["fmu", "build", "--model", "oscillator"]) == 2


def test_model_cores_come_from_the_core_dir_given(tmp_path: Path) -> None:
    # without core_dir the oscillator core is looked for (and not found) in sources_dir()
    with pytest.raises(ParameterError, match="oscillator.c") as exc:
        build_fmu(oscillator_spec(), tmp_path)
    assert exc.value.field == "fmu.core_sources"
    assert str(sources_dir()) in exc.value.allowed
    assert not list(tmp_path.iterdir())


def test_sources_in_the_fmu_rebuild_the_binary(fmu_path: Path, tmp_path: Path) -> None:
    from auvlab.fmu import compile_shared

    with zipfile.ZipFile(fmu_path) as zf:
        zf.extractall(tmp_path / "x")
    src = tmp_path / "x" / "sources"
    lib = compile_shared(sorted(src.glob("*.c")), tmp_path / "rebuilt.so", [src], werror=True)
    so = ctypes.CDLL(str(lib))
    assert hasattr(so, "fmi2DoStep") and hasattr(so, "fmi2Instantiate")
    # only the fmi2 functions are exported: the core's symbols stay private
    assert not hasattr(so, "model_do_step") and not hasattr(so, "model_initialize")
