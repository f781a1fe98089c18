"""Calls outside the state machine or with bad arguments: each answers
Error with a logged message and never crashes. And bad input to ``auvlab fmu``: each a
named error with exit code 2 before anything is built."""

from __future__ import annotations

import ctypes
import shutil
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
    assert s.fmu.getReal([s.vr["run.guidance_period"]]) == [0.1]  # parameters can be read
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


# ------------------------------------------------------- bad command-line input ------
# Each is refused with exit code 2 and an `auvlab: error:` line on stderr naming the
# option, before anything is compiled: nothing on stdout, no traceback, no .fmu.
def _refused(argv: list[str], capsys: pytest.CaptureFixture[str], named: str) -> str:
    from auvlab.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert out == ""
    assert "Traceback" not in err
    assert named in err, err
    return err


@pytest.mark.parametrize("command", [["build"], ["cosim", "--case", "still_los1"],
                                     ["cosim", "--parts", "--duration", "5"]])
def test_an_out_that_is_a_file_is_refused_before_any_build(
        command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "a_file"
    target.write_text("")
    _refused(["fmu", *command, "--out", str(target)], capsys, "--out")
    assert not list(tmp_path.rglob("*.fmu"))


@pytest.mark.parametrize("content, named", [
    (None, "--scenario"),
    (b"x = [\n", "--scenario"),
    (b'name = "\xe9"\n', "--scenario"),  # latin-1, not UTF-8
    (b"[no_such_section]\nk = 1\n", "no_such_section"),
    (b"[path]\nwaypoints = 5\n", "path.waypoints"),
], ids=["missing", "bad TOML", "latin-1", "unknown key", "wrong shape"])
def test_scenario_errors_name_the_scenario_option_or_the_field(
        content: bytes | None, named: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "sc.toml"
    if content is not None:
        path.write_bytes(content)
    err = _refused(["fmu", "build", "--scenario", str(path), "--out", str(tmp_path)], capsys,
                   named)
    assert "--config" not in err
    assert not list(tmp_path.rglob("*.fmu"))


@pytest.mark.parametrize("cc", ["/nonexistent/cc", "", "no-such-compiler-xyz -O2", 'gcc "'])
@pytest.mark.parametrize("command", [["build"], ["cosim", "--case", "still_los1"]])
def test_a_bad_cc_is_an_error_naming_cc(cc: str, command: list[str], tmp_path: Path,
                                        monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("CC", cc)
    err = _refused(["fmu", *command, "--out", str(tmp_path)], capsys, "CC = ")
    assert repr(cc) in err
    assert not list(tmp_path.rglob("*.fmu"))


def test_cc_is_split_into_words_like_make_does(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    from auvlab.fmu.build import compile_shared, compiler_command

    gcc = shutil.which("gcc") or shutil.which("cc")
    assert gcc is not None
    src = tmp_path / "probe.c"
    # compiles only if the words after the compiler in $CC reach the command line
    src.write_text("#ifndef AUVLAB_CC_WORDS\n#error CC flags dropped\n#endif\n"
                   "int auvlab_probe(void) { return AUVLAB_CC_WORDS; }\n")
    monkeypatch.setenv("CC", f"'{gcc}' -DAUVLAB_CC_WORDS=42")
    assert compiler_command() == [gcc, "-DAUVLAB_CC_WORDS=42"]
    lib = compile_shared([src], tmp_path / "probe.so", hide_symbols=False)
    assert ctypes.CDLL(str(lib)).auvlab_probe() == 42
    monkeypatch.delenv("CC")
    assert compiler_command()[0] in ("gcc", "cc")


@pytest.mark.parametrize("argv, named", [
    (["fmu", "build", "--case", "no_such_case"], "--case"),
    (["fmu", "cosim", "--case", "no_such_case"], "--case"),
    (["fmu", "cosim", "--parts", "--case", "no_such_case"], "--case"),
    (["fmu", "cosim", "--scheme", "jacobi"], "--scheme"),  # no effect without --parts
    (["fmu", "cosim", "--step", "0.1"], "--step"),
    (["fmu", "cosim", "--duration", "5"], "--duration"),
    (["fmu", "cosim", "--parts", "--all-signals"], "--all-signals"),  # no effect there
    (["fmu", "build", "--model", "oscillator"], "--model"),  # the test model is gone
])
def test_options_without_effect_or_unknown_values_are_refused(
        argv: list[str], named: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    _refused([*argv, "--out", str(tmp_path)], capsys, named)
    assert not list(tmp_path.rglob("*.fmu"))


def test_every_part_takes_the_scenario_of_case() -> None:
    # every spec function of MODELS (the --part choices) takes the scenario: the start
    # values differ between two paper cases (checks the spec functions, not the CLI)
    from auvlab.fmu.models import MODELS
    from auvlab.studies.experiments import paper_scenario

    still, wave = paper_scenario("still_mpc"), paper_scenario("wave_mpc")
    assert set(MODELS) == {"closed-loop", "plant", "controller"}
    for part, make in MODELS.items():
        a, b = make(still), make(wave)
        starts_a = {v.name: v.start for v in a.variables}
        starts_b = {v.name: v.start for v in b.variables}
        assert starts_a != starts_b, part
