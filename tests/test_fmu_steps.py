"""Any communication step h > 0 and any stop time: the closed-loop FMU
integrates internally up to each communication point and fires the guidance law at its
own instants k T, so the samples on a common time grid do not depend on h.

Through fmpy (FMI 2.0 and 3.0) and through a plain C master (tests/fmu_host/host.c,
compiled here with gcc and no -lm, dlopen). The internal RK4 step is T / substeps =
0.01 s: h = 0.01, 0.05, 0.25, 1.0 are multiples of it (positions within 1e-9 m of the
h = T run required), h = 1/3 is not (1e-6 m required); stop times off the grid.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402

from auvlab.fmu import build_fmu  # noqa: E402
from auvlab.fmu.build import fmi_header_dir, platform_dir, platform_tuple  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402
from auvlab.studies.experiments import paper_scenario  # noqa: E402

POS = ("xi", "eta", "zeta")
T = 0.1
STEPS = (0.01, 0.05, 0.25, 1.0 / 3.0, 1.0)
ON_SUBSTEP_GRID = {0.01: True, 0.05: True, 0.25: True, 1.0 / 3.0: False, 1.0: True}
HOST = Path(__file__).parent / "fmu_host" / "host.c"


def _default_fmu(tmp_path_factory: pytest.TempPathFactory, version: str) -> Path:
    return build_fmu(closed_loop_spec(paper_scenario("wave_mpc")),
                     tmp_path_factory.mktemp(f"steps{version}"), fmi_version=version)


@pytest.fixture(scope="module", params=["2.0", "3.0"])
def fmu(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _default_fmu(tmp_path_factory, request.param)


def _run(fmu: Path, h: float, stop: float) -> dict[str, np.ndarray]:
    res = fmpy.simulate_fmu(str(fmu), stop_time=stop, output_interval=h, output=list(POS))
    return {"time": np.asarray(res["time"]), **{n: np.asarray(res[n]) for n in POS}}


def _common(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the times a and b share (to 1e-9 s)."""
    _, ia, ib = np.intersect1d(np.round(a, 9), np.round(b, 9), return_indices=True)
    return ia, ib


def _worst(ref: dict[str, np.ndarray], other: dict[str, np.ndarray]) -> tuple[float, int]:
    ia, ib = _common(ref["time"], other["time"])
    worst = max(float(np.max(np.abs(ref[n][ia] - other[n][ib]))) for n in POS)
    return worst, len(ia)


@pytest.fixture(scope="module")
def reference(fmu: Path) -> dict[str, np.ndarray]:
    # the h = T run; the paper case wave_mpc ends at the path end near 146 s
    return _run(fmu, T, 146.3)


@pytest.mark.parametrize("h", STEPS)
def test_samples_do_not_depend_on_the_communication_step(fmu: Path, h: float,
                                                         reference: dict) -> None:
    run = _run(fmu, h, 146.3)
    worst, n = _worst(reference, run)
    assert n >= 146  # the common grid covers the whole run (integer seconds at least)
    assert worst <= (1e-9 if ON_SUBSTEP_GRID[h] else 1e-6), worst
    # the run ends at the same last sample: the path end, whatever h
    assert run["time"][-1] == pytest.approx(reference["time"][-1], abs=max(h, T))


def test_off_grid_points_agree_with_the_trajectory(fmu: Path) -> None:
    # the samples of the h = 1/3 run that are not on the 0.01 s grid (partial RK4 steps)
    # against a cubic interpolation of the h = 0.01 run
    from scipy.interpolate import CubicSpline

    fine = _run(fmu, 0.01, 60.0)
    third = _run(fmu, 1.0 / 3.0, 60.0)
    off = np.abs(third["time"] * 100 - np.round(third["time"] * 100)) > 1e-6
    assert off.sum() > 100
    for n in POS:
        spline = CubicSpline(fine["time"], fine[n])
        err = np.max(np.abs(spline(third["time"][off]) - third[n][off]))
        assert err < 1e-6, (n, err)


@pytest.mark.parametrize("stop, h", [(37.35, 0.25), (12.345, 1.0), (7.0, 1.0 / 3.0)])
def test_stop_times_off_the_grid(fmu: Path, stop: float, h: float) -> None:
    run = _run(fmu, h, stop)
    assert run["time"][-1] == pytest.approx(stop, abs=1e-9)
    fine = _run(fmu, 0.005, stop)  # 0.005: a partial RK4 step every other point
    assert fine["time"][-1] == pytest.approx(stop, abs=1e-9)
    for n in POS:  # the value at the stop time itself, two different ways to get there
        assert abs(run[n][-1] - fine[n][-1]) < 1e-6


# ------------------------------------------------------------------------------------
# the plain C host
# ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def host(tmp_path_factory: pytest.TempPathFactory) -> Path:
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc not available")
    out = tmp_path_factory.mktemp("host") / "host"
    # deliberately no -lm: the FMU's binary must bring what it needs
    subprocess.run([gcc, "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror",
                    f"-I{fmi_header_dir()}", str(HOST), "-o", str(out), "-ldl"],
                   check=True, capture_output=True, text=True)
    return out


def host_spec(unzipdir: str, names: tuple[str, ...] = POS, library: Path | None = None) -> str:
    md = read_model_description(unzipdir)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ident = md.coSimulation.modelIdentifier
    if md.fmiVersion == "2.0":
        plat, ext = platform_dir()
        token, version = md.guid, 2
    else:
        plat, ext = platform_tuple()
        token, version = md.instantiationToken, 3
    lib = library or Path(unzipdir, "binaries", plat, ident + ext)
    return f"{version}:{lib}:{token}:" + ",".join(str(vr[n]) for n in names)


def run_host(host: Path, specs: list[str], start: float, stop: float, h: float,
             *flags: str) -> dict[int, list[list[float]]]:
    proc = subprocess.run([str(host), *flags, repr(start), repr(stop), repr(h), *specs],
                          capture_output=True, text=True, check=False, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows: dict[int, list[list[float]]] = {}
    for line in proc.stdout.splitlines():
        parts = line.split()
        if parts[1] == "status":
            continue
        rows.setdefault(int(parts[0]), []).append([float(x) for x in parts[1:]])
    return rows


@pytest.mark.parametrize("h", STEPS)
def test_plain_c_host_any_step(fmu: Path, host: Path, h: float, reference: dict,
                               tmp_path: Path) -> None:
    unz = extract(str(fmu), str(tmp_path / "x"))
    rows = np.array(run_host(host, [host_spec(unz)], 0.0, 146.3, h)[0])
    run = {"time": rows[:, 0], **{n: rows[:, 1 + i] for i, n in enumerate(POS)}}
    worst, n = _worst(reference, run)
    assert n >= 146
    assert worst <= (1e-9 if ON_SUBSTEP_GRID[h] else 1e-6), worst


def test_plain_c_host_stop_time_off_the_grid(fmu: Path, host: Path, tmp_path: Path) -> None:
    unz = extract(str(fmu), str(tmp_path / "x"))
    rows = np.array(run_host(host, [host_spec(unz)], 0.0, 12.345, 0.25,
                             "--stop-time-defined")[0])
    assert rows[-1, 0] == pytest.approx(12.345, abs=1e-12)
    ref = _run(fmu, 0.005, 12.345)
    assert np.max(np.abs(rows[-1, 1:] - np.array([ref[n][-1] for n in POS]))) < 1e-6
