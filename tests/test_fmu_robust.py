"""Calls outside the state machine or with bad arguments: each answers
Error with a logged message and never crashes."""

from __future__ import annotations

import ctypes
from pathlib import Path

import pytest

fmpy = pytest.importorskip("fmpy")
from fixtures.fmu_slave import LoggedSlave  # noqa: E402
from fixtures.oscillator import build_oscillator  # noqa: E402
from fmpy import extract  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

from auvlab.fmu import build_fmu  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory: pytest.TempPathFactory) -> str:
    fmu = build_fmu(closed_loop_spec(), tmp_path_factory.mktemp("robust"))
    return extract(str(fmu), str(tmp_path_factory.mktemp("robust_x")))


def _call(s: LoggedSlave, name: str, *args: object) -> int:
    fn = getattr(s.fmu.dll, name)
    fn.restype = ctypes.c_int
    return fn(s.fmu.component, *args)


def test_set_debug_logging_with_null_categories(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    assert _call(s, "fmi2SetDebugLogging", ctypes.c_int(1), ctypes.c_size_t(2), None) == 3
    assert any("NULL categories" in m for m in s.errors())
    s.initialize()  # still usable
    s.close()


def test_outputs_have_no_value_before_initialisation(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    with pytest.raises(FMICallException) as exc:
        s.get("xi")
    assert exc.value.status == 3
    assert any("output 'xi' has no value before initialisation" in m for m in s.errors())
    assert s.fmu.getReal([s.vr["run.T"]]) == [0.1]  # parameters can be read
    s.close()


def test_null_value_arrays_are_errors(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    assert _call(s, "fmi2GetReal", None, ctypes.c_size_t(2), None) == 3
    assert any("NULL value reference array" in m for m in s.errors())
    s.close()


@pytest.mark.parametrize("h, text", [(1e300, "is too long"), (1e12, "is too long"),
                                     (5.0, "goes past the stop time")])
def test_huge_steps_and_steps_past_the_stop_time(unzipped: str, h: float, text: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize(stop_time=3.0)
    with pytest.raises(FMICallException):
        s.step(h)
    assert any(text in m for m in s.errors()), s.messages
    s.time = 0.0
    s.step(1.0)  # nothing changed
    s.close()


def test_calls_after_terminate_are_errors(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    s.step(0.5)
    s.fmu.terminate()
    with pytest.raises(FMICallException):
        s.step(0.1)
    assert any("not allowed in phase 'terminated'" in m for m in s.errors())
    assert s.get("xi")  # outputs stay readable
    s.fmu.freeInstance()


def _corrupt(blob: bytes, offset: int, value: int) -> bytes:
    bad = bytearray(blob)
    bad[offset:offset + 4] = value.to_bytes(4, "little", signed=True)
    return bytes(bad)


def test_corrupt_serialised_states_are_refused_field_by_field(unzipped: str) -> None:
    s = LoggedSlave(unzipped)
    s.initialize()
    s.step(1.0)
    blob = bytes(s.fmu.serializeFMUstate(s.fmu.getFMUstate()))
    header = len(b"auvlab-fmu-state-v1\0") + len(s.model_description.guid) + 1 + 8
    snapshot = header + 8  # after the SavedState magic (aligned to 8)
    cases = {
        "phase out of range": _corrupt(blob, snapshot, 40),
        "a flag is neither 0 nor 1": _corrupt(blob, snapshot + 4, 7),
    }
    for why, bad in cases.items():
        s.messages.clear()
        with pytest.raises(FMICallException):
            s.fmu.deSerializeFMUstate(bad)
        assert any(why in m for m in s.errors()), (why, s.messages)
    # the model's own counters: flip bytes across the private state
    refused = 0
    for offset in range(len(blob) - 4000, len(blob) - 8, 97):
        bad = bytearray(blob)
        bad[offset:offset + 8] = b"\xff" * 8
        try:
            st = s.fmu.deSerializeFMUstate(bytes(bad))
        except FMICallException:
            refused += 1
            continue
        # accepted (a NaN in, e.g., a QP matrix is plausible data): stepping from it
        # either works with finite outputs or is an error naming the output
        s.fmu.setFMUstate(st)
        s.fmu.freeFMUstate(st)
        s.messages.clear()
        try:
            s.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=0.3)
            assert all(abs(x) < 1e300 for x in s.get("xi", "eta", "zeta", "V_yaw"))
        except FMICallException:
            assert s.errors()
            s.fmu.reset()
            s.initialize()
            s.step(1.0)
    assert refused >= 3
    s.close()


def test_non_finite_output_is_an_error_naming_the_variable(tmp_path: Path) -> None:
    unz = extract(str(build_oscillator(tmp_path)), str(tmp_path / "x"))
    s = LoggedSlave(unz)
    with pytest.raises(FMICallException):
        s.initialize({"x0": 1e200})  # x finite, energy 0.5 k x^2 = inf
    assert any("output energy = inf is not finite" in m for m in s.errors()), s.messages
    s.fmu.freeInstance()
