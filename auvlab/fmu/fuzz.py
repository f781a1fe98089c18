"""Build and run the FMU fuzzing master ``tests/fmu_fuzz/fuzz.c``.

[`build_fuzzer()`][auvlab.fmu.fuzz.build_fuzzer] compiles the master together with the
sources of a freshly built closed-loop FMI 2.0 FMU (``sources/`` of the archive, so
exactly what ships) under ``-fsanitize=address,undefined``;
[`run_fuzzer()`][auvlab.fmu.fuzz.run_fuzzer] runs ``params`` or ``calls`` cases (each in
its own child process) and returns the counts the master prints. The sanitizers end a
child with exit code 86, counted as a sanitizer report.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import zipfile
from pathlib import Path

from auvlab.fmu.build import FMUBuildError, build_fmu, compiler_command, fmi_header_dir

SANITIZER_FLAGS = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g", "-O1")
FIELDS = ("tried", "refused", "ran", "crashed", "nonfinite_ok", "sanitizer", "bad_status")


def fuzz_source() -> Path:
    """``tests/fmu_fuzz/fuzz.c`` of the repository."""
    return Path(__file__).resolve().parents[2] / "tests" / "fmu_fuzz" / "fuzz.c"


def build_fuzzer(out_dir: str | Path, sanitize: bool = True) -> Path:
    """Compile the fuzzing master with the closed-loop FMU's shipped sources."""
    from auvlab.fmu.closed_loop import closed_loop_spec

    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="auvlab-fuzz-") as tmp:
        fmu = build_fmu(closed_loop_spec(), tmp)
        src = Path(tmp, "src")
        with zipfile.ZipFile(fmu) as zf:
            for name in zf.namelist():
                if name.startswith("sources/"):
                    zf.extract(name, src)
        sources = src / "sources"
        units = [sources / n for n in ("fmi2_cs.c", "fmu_core.c", "closed_loop.c", "boxqp.c")]
        exe = out_dir / ("fuzz_asan" if sanitize else "fuzz")
        cmd = [*compiler_command(), "-std=c99", "-ffp-contract=off", "-Wall", "-Wextra",
               *(SANITIZER_FLAGS if sanitize else ("-O2",)), f"-I{sources}",
               f"-I{fmi_header_dir()}", str(fuzz_source()), *map(str, units), "-o",
               str(exe), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise FMUBuildError(f"compiling the fuzzer failed: {' '.join(cmd)}\n{proc.stderr}")
    return exe


def run_fuzzer(exe: str | Path, mode: str, n: int, seed: int = 1,
               timeout: float = 3600.0) -> tuple[dict[str, int], str]:
    """Run ``n`` cases of ``mode`` ('params' or 'calls'); the counts and the stderr text."""
    env = dict(os.environ)
    env["ASAN_OPTIONS"] = "exitcode=86:detect_leaks=1:abort_on_error=0"
    env["UBSAN_OPTIONS"] = "halt_on_error=1:exitcode=86:print_stacktrace=1"
    proc = subprocess.run([str(exe), mode, str(n), str(seed)], capture_output=True,
                          text=True, check=True, timeout=timeout, env=env)
    words = proc.stdout.split()
    counts = {words[i]: int(words[i + 1]) for i in range(1, len(words) - 1, 2)}
    return counts, proc.stderr
