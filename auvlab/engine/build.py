"""Building the compiled closed loop behind ``--engine c`` and caching it.

The library is compiled from the FMU's own model core (``closed_loop.c`` with
``boxqp.c``, paper eqs. (1)-(55) in C, see [`auvlab.fmu.closed_loop`][auvlab.fmu.closed_loop])
and the small driver ``engine_run.c`` that runs a whole case, all from
``fmu/``, plus the generated ``model_vars.h`` of a closed-loop variable
table with fixed array capacities (waypoints and wave components; the smallest power of
two >= 16 / >= 64 that holds the scenario, so one library serves nearly every case).

Cache. The library lives in ``<cache>/engine/<key>/libauvlab_engine<ext>``, where
``<cache>`` is ``$AUVLAB_CACHE_DIR``, else ``$XDG_CACHE_HOME/auvlab``, else
``~/.cache/auvlab``, and ``<key>`` is a hash of every source text, the generated header,
the compiler (resolved path, size, modification time) and the flags. A build compiles
into a temporary file in the key's folder and renames it into place, so two processes
building at once, or a build killed half-way, never leave a partial library behind.

Compiler: ``$CC`` when set (it must exist: ``CC=/nonexistent`` means "no compiler"),
otherwise ``cc``, then ``gcc``.

Flags: ``-O3 -std=c99 -ffp-contract=off -fno-math-errno -fvisibility=hidden`` and ``-lm``,
plus ``-march=native`` on Linux (``$AUVLAB_ENGINE_NATIVE=0`` turns it off). None of them
changes a single result bit relative to the FMU's ``-O2`` build: ``-ffp-contract=off``
forbids fused multiply-adds, nothing allows reassociation (no ``-ffast-math``), and
``-fno-math-errno`` only stops libm calls from setting ``errno`` (which nothing reads),
so the compiler may merge repeated ``sin``/``cos`` of one angle. ``-O3`` and
``-march=native`` only pick other instructions for the same IEEE operations
(tests/test_engine.py checks parity with the Python reference). Because a native build
only runs on this kind of processor, the cache key then also holds the processor's
identity (its model name and feature flags from ``/proc/cpuinfo``), so a cache folder
shared between machines never hands one machine another's library.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

#: Source files of the library, from fmu/ (the FMU's core and the driver).
SOURCES: tuple[str, ...] = ("engine_run.c", "closed_loop.c", "boxqp.c", "boxqp.h",
                            "array_math.h", "envelope.h", "model_api.h")
#: Translation units compiled (closed_loop.c is included by engine_run.c).
UNITS: tuple[str, ...] = ("engine_run.c", "boxqp.c")
FLAGS: tuple[str, ...] = ("-shared", "-fPIC", "-O3", "-std=c99", "-ffp-contract=off",
                          "-fno-math-errno", "-fvisibility=hidden", "-Wall", "-Wextra")
#: Added on Linux when the processor can be identified (see the module docstring).
NATIVE_FLAGS: tuple[str, ...] = ("-march=native",)
NATIVE_ENV = "AUVLAB_ENGINE_NATIVE"
LIBS: tuple[str, ...] = ("-lm",)
#: Bumped when the Python side changes how it calls the library.
ABI = 1
CACHE_ENV = "AUVLAB_CACHE_DIR"
MIN_PATH_CAPACITY = 16
MIN_WAVE_CAPACITY = 64


class EngineUnavailableError(RuntimeError):
    """The C engine cannot be built or loaded here; the message says why (one line)."""


@dataclass(frozen=True)
class BuildPlan:
    """What one library is made of: sources, flags, compiler and its cache location."""

    capacities: tuple[int, int]
    texts: dict[str, str]
    compiler: tuple[str, ...]
    key: str
    library: Path
    flags: tuple[str, ...] = FLAGS


def cache_dir() -> Path:
    """The cache root (``$AUVLAB_CACHE_DIR``, ``$XDG_CACHE_HOME/auvlab`` or
    ``~/.cache/auvlab``)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "auvlab"


def find_c_compiler() -> tuple[str, ...]:
    """The compiler command: ``$CC`` if set (it must exist), else ``cc``, else ``gcc``.

    Raises:
        EngineUnavailableError: no usable compiler.
    """
    cc = os.environ.get("CC")
    if cc is not None and cc.strip():
        parts = shlex.split(cc)
        exe = shutil.which(parts[0])
        if exe is None:
            raise EngineUnavailableError(f"the C compiler CC={cc} was not found")
        return (exe, *parts[1:])
    for name in ("cc", "gcc"):
        exe = shutil.which(name)
        if exe:
            return (exe,)
    raise EngineUnavailableError("no C compiler found (set CC, or install cc/gcc)")


def processor_identity() -> str | None:
    """Model name and feature flags of this machine's processor (Linux), else None."""
    if platform.system() != "Linux":
        return None
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return None
    keep = []
    for line in text.splitlines():
        name = line.partition(":")[0].strip()
        if name in ("model name", "flags", "Features", "CPU implementer", "CPU part") \
                and line not in keep:
            keep.append(line)
    return "\n".join(keep) if keep else None


def build_flags() -> tuple[tuple[str, ...], str]:
    """The compiler flags and the machine text that enters the cache key."""
    ident = None if os.environ.get(NATIVE_ENV, "1") == "0" else processor_identity()
    if ident is None:
        return FLAGS, ""
    return FLAGS + NATIVE_FLAGS, ident


def library_suffix() -> str:
    return {"Darwin": ".dylib", "Windows": ".dll"}.get(platform.system(), ".so")


def capacities_for(n_waypoints: int, n_waves: int) -> tuple[int, int]:
    """Array capacities of the library that runs a scenario with these sizes."""
    def bucket(n: int, minimum: int) -> int:
        cap = minimum
        while cap < n:
            cap *= 2
        return cap
    return bucket(n_waypoints, MIN_PATH_CAPACITY), bucket(n_waves, MIN_WAVE_CAPACITY)


def _header(capacities: tuple[int, int]) -> str:
    from auvlab.fmu.build import vars_header
    from auvlab.fmu.closed_loop import closed_loop_spec, closed_loop_variables
    from auvlab.settings.scenario import Scenario

    sc = Scenario()
    spec = closed_loop_spec(sc)
    spec = replace(spec, variables=closed_loop_variables(
        sc, path_capacity=capacities[0], wave_capacity=capacities[1]))
    return vars_header(spec, "{auvlab-engine}")


def plan_build(capacities: tuple[int, int]) -> BuildPlan:
    """The sources, compiler and cache path of the library with ``capacities``.

    Raises:
        EngineUnavailableError: no compiler, or a source file is missing.
    """
    from auvlab.fmu.build import sources_dir

    src = sources_dir()
    texts: dict[str, str] = {}
    for name in SOURCES:
        path = src / name
        if not path.is_file():
            raise EngineUnavailableError(f"C source {path} is missing")
        texts[name] = path.read_text()
    texts["model_vars.h"] = _header(capacities)
    compiler = find_c_compiler()
    flags, machine = build_flags()
    st = os.stat(compiler[0])
    h = hashlib.sha256()
    h.update(f"abi {ABI}\n{sys.platform} {platform.machine()}\n".encode())
    h.update(("compiler " + " ".join(compiler) + f" {st.st_size} {st.st_mtime_ns}\n").encode())
    h.update(("flags " + " ".join(flags + LIBS) + "\n").encode())
    if machine:
        h.update(("processor " + machine + "\n").encode())
    for name in sorted(texts):
        h.update(f"--{name}--\n".encode())
        h.update(texts[name].encode())
    key = h.hexdigest()[:24]
    lib = cache_dir() / "engine" / key / f"libauvlab_engine{library_suffix()}"
    return BuildPlan(capacities, texts, compiler, key, lib, flags)


def build_library(plan: BuildPlan) -> Path:
    """Compile ``plan`` into its cache path (atomically) unless it is already there.

    Raises:
        EngineUnavailableError: the folder is not writable or the compiler failed.
    """
    if plan.library.is_file():
        return plan.library
    folder = plan.library.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="auvlab-engine-") as tmp:
            for name, text in plan.texts.items():
                Path(tmp, name).write_text(text)
            fd, out = tempfile.mkstemp(dir=folder, prefix=".build-", suffix=".tmp")
            os.close(fd)
            try:
                units = [str(Path(tmp, u)) for u in UNITS]
                cmd = [*plan.compiler, *plan.flags, f"-I{tmp}", *units, "-o", out, *LIBS]
                proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
                if proc.returncode != 0 and plan.flags != FLAGS:
                    # a compiler without -march=native: the portable build (same numbers)
                    cmd = [*plan.compiler, *FLAGS, f"-I{tmp}", *units, "-o", out, *LIBS]
                    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
                if proc.returncode != 0:
                    first = (proc.stderr.strip().splitlines() or ["(no output)"])[0]
                    raise EngineUnavailableError(f"compiling the C engine failed: {first}")
                os.chmod(out, 0o755)
                os.replace(out, plan.library)
            finally:
                Path(out).unlink(missing_ok=True)
    except OSError as exc:
        raise EngineUnavailableError(f"cannot build the C engine in {folder}: {exc}") from exc
    return plan.library
