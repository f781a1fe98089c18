"""The fuzzing master tests/fmu_fuzz/fuzz.c (issue 10, item 3) under AddressSanitizer and
UndefinedBehaviorSanitizer: 2,000 random parameter sets and 2,000 random FMI call
sequences on the closed-loop FMI 2.0 FMU's shipped sources. Goal and requirement:
0 crashes, 0 non-finite outputs answered with fmi2OK, 0 sanitizer reports, every status
a valid one. (benchmarks/bench_fmu_fuzz.py runs 10,000 of each.)"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

pytest.importorskip("fmpy")

from auvlab.fmu.build import FMUBuildError  # noqa: E402
from auvlab.fmu.fuzz import build_fuzzer, run_fuzzer  # noqa: E402


@pytest.fixture(scope="module")
def fuzzer(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    try:
        return build_fuzzer(tmp_path_factory.mktemp("fuzz"))
    except FMUBuildError as exc:  # e.g. no sanitizer runtime installed
        pytest.skip(f"cannot build with sanitizers: {exc}")


@pytest.mark.parametrize("mode", ["params", "calls"])
def test_fuzzing_finds_no_crash_no_nonfinite_output_no_sanitizer_report(
        fuzzer: Path, mode: str) -> None:
    counts, log = run_fuzzer(fuzzer, mode, 2000, seed=20240610)
    assert counts["tried"] == 2000
    assert counts["crashed"] == 0, log[-3000:]
    assert counts["sanitizer"] == 0, log[-3000:]
    assert counts["nonfinite_ok"] == 0, log[-3000:]
    assert counts["bad_status"] == 0, log[-3000:]
    assert counts["refused"] + counts["ran"] == 2000
    if mode == "params":
        # both kinds occur: random sets are refused with a message or run
        assert counts["ran"] >= 400 and counts["refused"] >= 400, counts


def test_the_harness_detects_a_sanitizer_report(tmp_path: Path) -> None:
    # the exit-code plumbing: a deliberate out-of-bounds read must be counted
    import subprocess

    from auvlab.fmu.build import compiler_command

    src = tmp_path / "oob.c"
    src.write_text("#include <stdlib.h>\nint main(int c, char **v) { int *p = malloc(4 * "
                   "sizeof *p); int x = p[c + 4]; free(p); (void)v; return x; }\n")
    exe = tmp_path / "oob"
    try:
        subprocess.run([*compiler_command(), "-fsanitize=address", "-g", str(src), "-o",
                        str(exe)], check=True, capture_output=True)
    except subprocess.CalledProcessError:
        pytest.skip("no AddressSanitizer")
    proc = subprocess.run([str(exe)], capture_output=True, check=False,
                          env={"ASAN_OPTIONS": "exitcode=86"})
    assert proc.returncode == 86
