"""The FMI 3.0 co-simulation build (fmu/fmi3_cs.c) of the same model cores:
validation, the closed loop against the Python reference, independent instances, reset,
FMU state, refused parameters and steps."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fixtures.oscillator import build_oscillator  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from auvlab.fmu import build_fmu  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402
from auvlab.fmu.cosim import cosim_case, start_values  # noqa: E402
from auvlab.studies.experiments import paper_scenario  # noqa: E402

WATCH = ("xi", "eta", "zeta", "psi", "delta_r")


@pytest.fixture(scope="module")
def cl3(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmu(closed_loop_spec(), tmp_path_factory.mktemp("cl3"), werror=True,
                     fmi_version="3.0")


@pytest.fixture(scope="module")
def cl3_dir(cl3: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(cl3), str(tmp_path_factory.mktemp("cl3_unzip")))


class Slave3:
    """An FMU3Slave that keeps its log messages."""

    def __init__(self, unzipdir: str, name: str = "inst") -> None:
        md = read_model_description(unzipdir)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.messages: list[str] = []

        def log(env, status, category, message):  # noqa: ANN001
            self.messages.append(message.decode())

        self._log = log
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(logMessage=log)
        self.time = 0.0

    def initialize(self, values: dict[str, object]) -> None:
        for k, v in values.items():
            kind = self.types[k]
            if kind == "Boolean":
                self.fmu.setBoolean([self.vr[k]], [bool(v)])
            elif kind == "Int32":
                self.fmu.setInt32([self.vr[k]], [int(v)])
            else:
                self.fmu.setFloat64([self.vr[k]], [float(v)])
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def run(self, n: int, h: float) -> np.ndarray:
        rows = []
        for _ in range(n):
            self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
            self.time += h
            rows.append(self.fmu.getFloat64([self.vr[w] for w in WATCH]))
        return np.array(rows)


def test_fmi3_builds_validate(cl3: Path, tmp_path: Path) -> None:
    assert validate_fmu(str(cl3)) == []
    osc = build_oscillator(tmp_path, werror=True, fmi_version="3.0")
    assert validate_fmu(str(osc)) == []
    md = read_model_description(str(cl3))
    assert md.fmiVersion == "3.0"
    assert float(md.coSimulation.fixedInternalStepSize) == pytest.approx(0.1)
    byname = {v.name: v for v in md.modelVariables}
    assert byname["time"].causality == "independent"
    assert byname["guidance.mpc.Np"].type == "Int32" and byname["xi"].type == "Float64"


def test_fmi3_oscillator_equals_fmi2(tmp_path: Path) -> None:
    f2 = build_oscillator(tmp_path)
    f3 = build_oscillator(tmp_path, fmi_version="3.0")
    r2 = fmpy.simulate_fmu(str(f2), output_interval=0.01, stop_time=2.0)
    r3 = fmpy.simulate_fmu(str(f3), output_interval=0.01, stop_time=2.0)
    np.testing.assert_array_equal(r2["x"], r3["x"])


@pytest.mark.slow
@pytest.mark.parametrize("case", ["still_mpc", "wave_los1"])
def test_fmi3_closed_loop_matches_python(case: str, cl3: Path) -> None:
    r = cosim_case(case, fmu_path=cl3)
    assert r.ok, [d for d in r.deviations if not d.ok]
    assert len(r.fmu) == len(r.reference)


def test_fmi3_instances_reset_and_state(cl3_dir: str) -> None:
    va = start_values(paper_scenario("wave_mpc"), 16, 64)
    vb = start_values(paper_scenario("still_los2"), 16, 64)
    a, b = Slave3(cl3_dir, "a"), Slave3(cl3_dir, "b")
    a.initialize(va)
    b.initialize(vb)
    ra, rb = [], []
    for _ in range(200):
        ra.append(a.run(1, 0.1)[0])
        rb.append(b.run(1, 0.1)[0])
    solo = Slave3(cl3_dir, "solo")
    solo.initialize(va)
    np.testing.assert_array_equal(solo.run(200, 0.1), np.array(ra))
    # reset + re-run
    solo.fmu.terminate()
    solo.fmu.reset()
    solo.time = 0.0
    solo.initialize(va)
    np.testing.assert_array_equal(solo.run(200, 0.1), np.array(ra))
    # FMU state round trip, also through bytes
    st = solo.fmu.getFMUState()
    blob = solo.fmu.serializeFMUState(st)
    t = solo.time
    ahead = solo.run(100, 0.1)
    solo.fmu.setFMUState(st)
    solo.time = t
    np.testing.assert_array_equal(solo.run(100, 0.1), ahead)
    st2 = solo.fmu.deserializeFMUState(blob)
    solo.fmu.setFMUState(st2)
    solo.time = t
    np.testing.assert_array_equal(solo.run(100, 0.1), ahead)
    solo.fmu.freeFMUState(st)
    solo.fmu.freeFMUState(st2)
    for s in (a, b, solo):
        s.fmu.terminate()
        s.fmu.freeInstance()


@pytest.mark.parametrize("name, value, text", [
    ("guidance.mpc.Np", -1, "parameter guidance.mpc.Np = -1 is not allowed"),
    ("path.zeta[1]", math.nan, "parameter path.zeta[1] = nan is not allowed"),
])
def test_fmi3_bad_parameter_fails_initialisation(cl3_dir: str, name: str, value: float,
                                                 text: str) -> None:
    values = start_values(paper_scenario("still_mpc"), 16, 64)
    values[name] = value
    s = Slave3(cl3_dir)
    with pytest.raises(FMICallException):
        s.initialize(values)
    assert any(text in m for m in s.messages), s.messages
    s.fmu.freeInstance()


def test_fmi3_any_step_is_accepted_and_bad_steps_are_refused(cl3_dir: str) -> None:
    s = Slave3(cl3_dir)
    s.initialize({})
    s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.25)
    for h in (0.0, math.nan, -1.0):
        with pytest.raises(FMICallException):
            s.fmu.doStep(currentCommunicationPoint=0.25, communicationStepSize=h)
    assert sum("must be a finite number > 0" in m for m in s.messages) == 3
    s.fmu.doStep(currentCommunicationPoint=0.25, communicationStepSize=0.05)
    s.fmu.freeInstance()


def test_fmi3_fixed_internal_step_follows_the_guidance_period(tmp_path: Path) -> None:
    from auvlab.settings.scenario import GuidanceSettings, MPCSettings, RunSettings, Scenario

    sc = Scenario(run=RunSettings(guidance_period=0.05),
                  guidance=GuidanceSettings(mpc=MPCSettings()))
    path = build_fmu(closed_loop_spec(sc), tmp_path, fmi_version="3.0")
    md = read_model_description(str(path))
    assert float(md.coSimulation.fixedInternalStepSize) == 0.05
    assert validate_fmu(str(path)) == []
