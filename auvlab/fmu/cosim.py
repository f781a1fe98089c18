"""Co-simulate the closed-loop FMU with fmpy and compare it with the Python reference.

[`run_fmu()`][auvlab.fmu.cosim.run_fmu] runs a built FMU for a scenario with
``fmpy.simulate_fmu`` (the scenario's settings passed as start values, output interval =
guidance period T) and returns a [`Trajectory`][auvlab.results.trajectory.Trajectory];
[`compare()`][auvlab.fmu.cosim.compare] measures the worst deviation of every signal
against the Python reference [`auvlab.model.loop.simulate()`][auvlab.model.loop.simulate];
[`cosim_case()`][auvlab.fmu.cosim.cosim_case] does both for one paper case and writes the
reference in the FMI cross-check layout
([`write_cross_check()`][auvlab.fmu.cosim.write_cross_check]).

Tolerances ([`TOLERANCES`][auvlab.fmu.cosim.TOLERANCES]) are absolute, per signal, over the
whole run. Both sides evaluate the same operations in the same order on the same libm, so
the measured deviations are at round-off level (about 1e-13 m); the tolerances leave room
for what is not bit-identical (LAPACK's inverse of the mass matrix, numpy's vectorised sums
of an irregular sea, a different compiler or libm). ``qp_time`` (the wall time of the guidance
step) is not compared.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from auvlab.errors import ParameterError
from auvlab.fmu.build import build_fmu, fmi_version_info
from auvlab.fmu.closed_loop import (
    MODEL_IDENTIFIER,
    closed_loop_spec,
    closed_loop_variables,
    stop_time,
)
from auvlab.fmu.spec import ModelSpec, expand
from auvlab.results.io import atomic_open
from auvlab.results.trajectory import SIGNALS, Trajectory
from auvlab.settings.scenario import Scenario

_POS = 1e-6  # m: the co-simulation's accuracy target
_ANG = 1e-7  # rad
_VEL = 1e-7  # m/s, rad/s

#: Absolute tolerance of each signal (None: not compared).
TOLERANCES: dict[str, float | None] = {
    "t": 1e-12,
    "xi": _POS, "eta": _POS, "zeta": _POS, "x_e": _POS, "y_e": _POS, "z_e": _POS,
    "xi_P": _POS, "eta_P": _POS, "zeta_P": _POS,
    "theta": _ANG, "psi": _ANG, "theta_e": _ANG, "psi_e": _ANG, "theta_ed": _ANG,
    "psi_ed": _ANG, "k_theta": _ANG, "k_psi": _ANG, "theta_F": _ANG, "psi_F": _ANG,
    "delta_s": _ANG, "delta_r": _ANG,
    "u_r": _VEL, "v_r": _VEL, "w_r": _VEL, "q": _VEL, "r": _VEL, "u_F": _VEL,
    "d_hat_x": _VEL, "u_w": _VEL, "v_w": _VEL, "w_w": _VEL,
    "sigma": 1e-8,
    "X_tau": 1e-5, "n_p": 1e-3,
    "d_hat_u": 1e-7, "d_hat_q": 1e-7, "d_hat_r": 1e-7,
    "s1": 1e-6, "s2": 1e-6, "s3": 1e-6,
    "V_surge": 1e-6, "V_pitch": 1e-6, "V_yaw": 1e-6,
    "qp_status": 0.0,
    # each side's own solver (Python: DAQP's dual active set; C: boxqp.c's primal active
    # set): iteration counts of two algorithms, not one quantity; their time neither
    "qp_iterations": None, "qp_time": None,
}


@dataclass(frozen=True)
class Deviation:
    """Worst absolute deviation of one signal, where it happened, and the verdict."""

    name: str
    worst: float
    time: float
    tolerance: float | None

    @property
    def ok(self) -> bool:
        return self.tolerance is None or self.worst <= self.tolerance


@dataclass
class CosimResult:
    """One case: the two trajectories, the per-signal deviations and the run times."""

    case: str
    reference: Trajectory
    fmu: Trajectory
    deviations: list[Deviation]
    python_seconds: float
    fmu_seconds: float
    files: list[Path] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return len(self.reference) == len(self.fmu) and all(d.ok for d in self.deviations)


def fmu_capacities(fmu_path: str | Path) -> tuple[int, int]:
    """(waypoint capacity, wave-component capacity) of a built closed-loop FMU."""
    from fmpy import read_model_description

    names = [v.name for v in read_model_description(str(fmu_path)).modelVariables]
    n_path = sum(1 for n in names if n.startswith("path.xi["))
    n_wave = sum(1 for n in names if n.startswith("wave_components.amplitude["))
    if n_path == 0:
        raise ParameterError("fmu", str(fmu_path), "a closed-loop FMU (auvlab_closed_loop)")
    return n_path, n_wave


def start_values(scenario: Scenario, path_capacity: int | None = None,
                 wave_capacity: int | None = None) -> dict[str, object]:
    """The FMU parameter values that make a closed-loop FMU with these array capacities
    run ``scenario`` (names as in the modelDescription). ParameterError if the scenario
    needs more waypoints or wave components than the FMU holds."""
    variables = closed_loop_variables(scenario, path_capacity=path_capacity,
                                      wave_capacity=wave_capacity)
    table = ModelSpec(MODEL_IDENTIFIER, "", (), variables)
    return {s.name: s.start for s in expand(table) if s.causality == "parameter"}


def run_fmu(fmu_path: str | Path, scenario: Scenario) -> Trajectory:
    """Co-simulate ``fmu_path`` (a closed-loop FMU) for ``scenario`` with fmpy.

    Works for the FMI 2.0 and the FMI 3.0 build. Runs ``fmpy.simulate_fmu`` from 0 to the
    scenario's duration (whole periods) with the output interval T; the FMU ends the run
    itself at the path end (FMI 2.0: fmi2Discard + fmi2Terminated; FMI 3.0:
    terminateSimulation), and the extra sample fmpy records then (flagged by the output
    ``path_end``) is dropped. Returns the signals of [`SIGNALS`][auvlab.results.trajectory.SIGNALS]
    (``t`` = the master's time).
    """
    import fmpy

    T = scenario.run.guidance_period
    stop = stop_time(scenario)
    names = [n for n in SIGNALS if n != "t"]
    res = fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=stop,
                            output_interval=T, output=[*names, "path_end"],
                            start_values=start_values(scenario, *fmu_capacities(fmu_path)))
    t = np.asarray(res["time"], dtype=float)
    keep = np.concatenate(([True], np.diff(t) > 0.5 * T))
    keep &= ~np.asarray(res["path_end"], dtype=bool)
    signals = {"t": t[keep]}
    for n in names:
        signals[n] = np.asarray(res[n], dtype=float)[keep]
    return Trajectory({n: signals[n] for n in SIGNALS}, {"scenario": scenario.name,
                                                          "source": str(fmu_path)})


def compare(reference: Trajectory, other: Trajectory,
            tolerances: dict[str, float | None] | None = None) -> list[Deviation]:
    """Worst absolute deviation of every signal of ``reference`` in ``other`` (over the
    common length; a length mismatch is reported by
    [`CosimResult.ok`][auvlab.fmu.cosim.CosimResult.ok])."""
    tol = TOLERANCES if tolerances is None else tolerances
    n = min(len(reference), len(other))
    out = []
    for name in reference.names:
        a = reference[name][:n]
        b = other[name][:n]
        if n == 0:
            out.append(Deviation(name, math.inf, math.nan, tol.get(name)))
            continue
        diff = np.abs(a - b)
        diff = np.where(np.isnan(diff), np.inf, diff)
        i = int(np.argmax(diff))
        out.append(Deviation(name, float(diff[i]), float(reference.t[i]), tol.get(name)))
    return out


def write_cross_check(folder: str | Path, case: str, reference: Trajectory, stop_time: float,
                      step: float, fmu_path: str | Path | None = None) -> list[Path]:
    """Write ``<folder>/<case>_ref.csv`` and ``<case>_ref.opt`` as the FMI cross-check
    rules lay them out (CSV: a ``time`` column then one quoted column per variable;
    options: StartTime, StopTime, StepSize, RelTol), and a copy of the FMU."""
    folder = Path(folder)
    names = [n for n in reference.names if n not in ("t", "qp_time")]
    csv_path = folder / f"{case}_ref.csv"
    with atomic_open(csv_path, "w", newline="") as fh:
        fh.write(",".join(['"time"'] + [f'"{n}"' for n in names]) + "\n")
        for i in range(len(reference)):
            row = [repr(float(reference.t[i]))] + [repr(float(reference[n][i])) for n in names]
            fh.write(",".join(row) + "\n")
    opt_path = folder / f"{case}_ref.opt"
    with atomic_open(opt_path, "w") as fh:
        fh.write(f"StartTime, 0.0\nStopTime, {stop_time!r}\nStepSize, {step!r}\n"
                 f"RelTol, 1e-6\n")
    files = [csv_path, opt_path]
    if fmu_path is not None:
        dest = folder / f"{case}.fmu"
        with atomic_open(dest, "wb") as fh:
            fh.write(Path(fmu_path).read_bytes())
        files.append(dest)
    return files


def cross_check_folder(root: str | Path, case: str, fmi_version: str = "2.0") -> Path:
    """``<root>/fmus/<fmi_version>/cs/<platform>/auvlab/<version>/<case>`` (platform:
    linux64 style for FMI 2.0, x86_64-linux style for 3.0)."""
    plat = fmi_version_info(fmi_version).platform()[0]
    version = closed_loop_spec().version
    return Path(root) / "fmus" / fmi_version / "cs" / plat / "auvlab" / version / case


def cosim_case(case: str, out_dir: str | Path | None = None, fmu_path: str | Path | None = None,
               scenario: Scenario | None = None) -> CosimResult:
    """Run paper case ``case`` in Python and as the FMU, compare, optionally write files.

    Args:
        case: one of
            [`auvlab.studies.experiments.PAPER_CASES`][auvlab.studies.experiments.PAPER_CASES]
            (names the scenario unless ``scenario`` is given).
        out_dir: where to write the cross-check files (None: write nothing).
        fmu_path: a built closed-loop FMU (None: build one into ``out_dir`` or a
            temporary folder).
        scenario: run this scenario instead of the paper case.
    """
    import tempfile

    from auvlab.model.loop import simulate
    from auvlab.studies.experiments import paper_scenario

    sc = scenario if scenario is not None else paper_scenario(case)
    t0 = time.perf_counter()
    ref = simulate(sc)
    t_py = time.perf_counter() - t0
    with tempfile.TemporaryDirectory(prefix="auvlab-cosim-") as tmp:
        if fmu_path is None:
            fmu_path = build_fmu(closed_loop_spec(sc), tmp)
        t0 = time.perf_counter()
        traj = run_fmu(fmu_path, sc)
        t_fmu = time.perf_counter() - t0
        result = CosimResult(case, ref, traj, compare(ref, traj), t_py, t_fmu)
        if out_dir is not None:
            from fmpy import read_model_description

            T = sc.run.guidance_period
            stop = stop_time(sc)
            version = read_model_description(str(fmu_path)).fmiVersion
            result.files = write_cross_check(cross_check_folder(out_dir, case, version), case,
                                             ref, stop, T, fmu_path)
    return result
