"""Portable binaries: the shipped binary needs no glibc symbol version
newer than 2.17 and exports only the FMI API; a rebuild from the FMU's own sources with
fmpy.build.build_platform_binary (auvlab.fmu.build.rebuild_binary: fmpy's CMake plus
-lm) gives the same results and loads in a plain C host that does not link libm; two
different FMUs loaded RTLD_GLOBAL into one process run side by side unchanged."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fixtures.oscillator import build_oscillator  # noqa: E402
from fmpy import extract  # noqa: E402
from test_fmu_steps import host, host_spec, run_host  # noqa: E402, F401

from auvlab.fmu import build_fmu  # noqa: E402
from auvlab.fmu.build import platform_dir, platform_tuple, rebuild_binary  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402

NEWEST_GLIBC = (2, 17)


def _objdump(flag: str, lib: Path) -> str:
    if shutil.which("objdump") is None:
        pytest.skip("objdump not available")
    return subprocess.run(["objdump", flag, str(lib)], capture_output=True, text=True,
                          check=True).stdout


@pytest.fixture(scope="module", params=["2.0", "3.0"])
def shipped(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
            ) -> tuple[Path, str, Path]:
    """(fmu, extracted folder, binary) of the closed loop."""
    version = request.param
    fmu = build_fmu(closed_loop_spec(), tmp_path_factory.mktemp(f"port{version}"),
                    fmi_version=version)
    unz = extract(str(fmu), str(tmp_path_factory.mktemp(f"port{version}_x")))
    plat, ext = platform_dir() if version == "2.0" else platform_tuple()
    return fmu, unz, Path(unz, "binaries", plat, "auvlab_closed_loop" + ext)


def test_no_glibc_symbol_newer_than_2_17(shipped: tuple[Path, str, Path]) -> None:
    text = _objdump("-T", shipped[2])
    versions = {tuple(int(x) for x in v.split(".")) for v in
                re.findall(r"GLIBC_([0-9]+(?:\.[0-9]+)+)", text)}
    assert versions, text[:500]
    assert max(versions) <= NEWEST_GLIBC, sorted(versions)
    # exp, pow are bound to their old versions (no @GLIBC_2.29)
    assert re.search(r"GLIBC_2\.2\.5\)?\s+exp\b", text) or "GLIBC_2.17" in text


def test_only_the_fmi_api_is_exported(shipped: tuple[Path, str, Path]) -> None:
    text = _objdump("-T", shipped[2])
    defined = [line.split()[-1] for line in text.splitlines()
               if ".text" in line or ".data" in line or ".rodata" in line or ".bss" in line]
    prefix = "fmi2" if "linux64" in str(shipped[2]) else "fmi3"
    assert defined and all(name.startswith(prefix) for name in defined), defined
    assert "libm.so" in _objdump("-p", shipped[2])  # NEEDED: libm


def test_rebuild_from_sources_gives_the_same_results_and_loads_in_a_plain_host(
        shipped: tuple[Path, str, Path], host: Path, tmp_path: Path) -> None:  # noqa: F811
    if shutil.which("cmake") is None:
        pytest.skip("cmake not available")
    fmu, unz, lib = shipped
    rebuilt_dir = extract(str(fmu), str(tmp_path / "rebuilt"))
    rebuilt = rebuild_binary(rebuilt_dir)
    assert rebuilt.read_bytes() != lib.read_bytes()  # really another build
    assert not [n for n in _exported(rebuilt) if not n.startswith(("fmi2", "fmi3"))]
    a = np.array(run_host(host, [host_spec(unz)], 0.0, 30.0, 0.25)[0])
    b = np.array(run_host(host, [host_spec(rebuilt_dir)], 0.0, 30.0, 0.25)[0])
    assert a.shape == b.shape and len(a) == 121
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-12)


def _exported(lib: Path) -> list[str]:
    return [line.split()[-1] for line in _objdump("-T", lib).splitlines() if ".text" in line]


def test_two_fmus_coexist_loaded_rtld_global(tmp_path: Path, host: Path) -> None:  # noqa: F811
    # two different FMUs, each with its own fmu_core / model_* internals: loaded
    # RTLD_GLOBAL, a visible internal of the first would be bound by the second
    cl = extract(str(build_fmu(closed_loop_spec(), tmp_path / "a")), str(tmp_path / "ax"))
    osc = extract(str(build_oscillator(tmp_path / "b", h=0.05)),
                  str(tmp_path / "bx"))
    specs = [host_spec(cl), host_spec(osc, names=("x", "v"))]
    together = run_host(host, specs, 0.0, 10.0, 0.1, "--global")
    alone_cl = run_host(host, specs[:1], 0.0, 10.0, 0.1, "--global")
    alone_osc = run_host(host, specs[1:], 0.0, 10.0, 0.1, "--global")
    assert len(together[0]) == len(alone_cl[0]) == 101
    assert together[0] == alone_cl[0]
    assert together[1] == alone_osc[0]
