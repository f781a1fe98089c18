"""Re-run the paper's path-following experiments (Sec. 5.2-5.3): the runner.

[`reproduce()`][auvlab.studies.reproduce.reproduce] takes the path (today's IPSO plan,
the paper's "path 1" -- the PSO plan of greatest curvature, Sec. 5.2 -- or the documented
fixed path; ``auvlab.studies.paths``), runs the six cases of
[`auvlab.studies.experiments`][auvlab.studies.experiments] on either engine
([`auvlab.engine`][auvlab.engine]: the compiled C core or the Python reference), computes
their metrics ([`auvlab.results.metrics`][auvlab.results.metrics]) and hands them to the
judge of ``auvlab.studies.claims``, where the paper's claims and their thresholds are a
table of data. One case is also run on the other engine and their largest difference
reported. The MPC step time (the wall time of the guidance step) is taken from the runs
themselves, labelled with the solver that ran it (the Python engine's configured back
end, daqp or cvxpy; the C engine's own box-QP solver, ``fmu/boxqp.c``); both Python back
ends are timed on the states the MPC actually met only when asked (``time_solvers=True``,
``auvlab reproduce --time-solvers``). The report (results.md, results.json, CSV,
figures) is written by ``auvlab.studies.report``.

Rudder statistics and RMS values are taken over a stated window (default from 60 s,
after every case has converged in still water, to the end of the shortest run); the
paper does not say which window it used. On one window the integral of square is the mean
square times the window length, so the two always give the same MPC-vs-LOS reduction,
while the paper reports different ones (49/46 % and 73/71 %): auvlab reports the mean
square over the window and the integral of square over the whole run (transient
included), and both statistics over both spans in results.json.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from auvlab.errors import ParameterError
from auvlab.model.guidance.mpc import MPCGuidance
from auvlab.model.path import NaturalCubicSpline
from auvlab.results.metrics import case_metrics, reduction_percent, signal_statistics
from auvlab.results.trajectory import Trajectory
from auvlab.settings.scenario import MPCSettings, Scenario
from auvlab.studies.claims import (
    CONVERGENCE_BAND,
    MPC_CASES,
    PAPER_MPC_STEP_MS,
    WAVE_CONVERGENCE_BAND,
    Verdict,
    judge,
    measurements,
)
from auvlab.studies.experiments import PAPER_CASES, WAVE_BOUNDARY_LAYER, paper_scenarios
from auvlab.studies.paths import PATH_CLEARANCE, FollowedPath, choose_path, ipso_path

WINDOW_START = 60.0  # s, start of the window of the rudder and RMS statistics

__all__ = ["CONVERGENCE_BAND", "PAPER_MPC_STEP_MS", "PATH_CLEARANCE", "WAVE_CONVERGENCE_BAND",
           "SOLVERS", "SOLVER_SIGNALS", "WINDOW_START", "Reproduction", "compare_engines",
           "planned_waypoints", "reproduce", "run_solver", "run_timing", "time_mpc_backends"]


@dataclass
class Reproduction:
    """Everything [`reproduce()`][auvlab.studies.reproduce.reproduce] found."""

    path: FollowedPath
    window: tuple[float, float]
    trajectories: dict[str, Trajectory]
    metrics: dict[str, dict[str, float]]
    statistics: dict[str, dict[str, float]]
    reductions: dict[str, dict[str, float]]
    mpc_timing: dict[str, dict[str, Any]]
    measurements: dict[str, float]
    claims: list[Verdict]
    wave_description: str = ""
    timings: dict[str, float] = field(default_factory=dict)
    engine: str = "python"
    engine_comparison: dict[str, Any] = field(default_factory=dict)

    @property
    def path_source(self) -> str:
        return self.path.source

    @property
    def waypoints(self) -> list[list[float]]:
        return self.path.waypoints

    @property
    def diverged(self) -> list[str]:
        """The cases whose run stopped because it diverged."""
        return [c for c, tr in self.trajectories.items()
                if str(tr.meta.get("stop_reason", "")).startswith("diverged")]


def planned_waypoints(seed: int) -> tuple[list[list[float]], str]:
    """IPSO waypoints with the paper's Sec. 5.1 settings and a clearance margin of
    ``PATH_CLEARANCE`` (1 m), and where they came from; the fixed path if the plan is
    infeasible."""
    p = ipso_path(seed)
    return p.waypoints, p.source


def time_mpc_backends(states: np.ndarray, settings: MPCSettings, u_rd: float, T: float,
                      ) -> dict[str, dict[str, Any]]:
    """Median and p95 step time (ms, wall time of building + solving) of each Python back
    end over ``states`` (rows y_e, z_e, theta_e, psi_e), with its ``solver`` label and
    ``source``, and the largest difference of their first moves."""
    out: dict[str, dict[str, Any]] = {}
    moves: dict[str, np.ndarray] = {}
    for backend in ("daqp", "cvxpy"):
        guidance = MPCGuidance(
            MPCSettings(**{**asdict(settings), "backend": backend}), u_rd, T)
        times, first = [], []
        for y_e, z_e, theta_e, psi_e in states:
            cmd = guidance.command(y_e, z_e, theta_e, psi_e)
            times.append(cmd.solve_time * 1e3)
            first.append((cmd.theta_ed, cmd.psi_ed))
        out[backend] = {"median_ms": float(np.median(times)),
                        "p95_ms": float(np.percentile(times, 95)), "steps": len(times),
                        "failures": guidance.failures, "solver": SOLVERS[backend],
                        "source": "timed on the states the MPC met (Python MPC)"}
        moves[backend] = np.asarray(first)
    out["agreement"] = {"max_abs_first_move_difference": float(
        np.max(np.abs(moves["daqp"] - moves["cvxpy"])))}
    return out


#: Case run on both engines by default, and how much of it (s); None = the whole case
#: (about a second on the Python engine for the 146 s of the fixed path, 1 % of that in C).
COMPARE_CASE = "wave_mpc"
COMPARE_DURATION: float | None = None
_POSITION_SIGNALS = ("xi", "eta", "zeta", "x_e", "y_e", "z_e", "xi_P", "eta_P", "zeta_P")
#: Signals each engine's own solver and clock make (the C core's box-QP solver against
#: DAQP or cvxpy: iteration counts of two algorithms, the time of two programs): not one
#: quantity on both engines, so the engine comparison leaves them out. ``qp_status``
#: (solved or failed) is compared: both engines must agree on it.
SOLVER_SIGNALS = ("qp_iterations", "qp_time")
#: The QP solver behind each label: the Python back ends and the C engine's own solver.
SOLVERS = {"daqp": "daqp", "cvxpy": "cvxpy (Parameters, CLARABEL)",
           "c": "boxqp (C, two channels)"}


def run_solver(engine: str, backend: str = "daqp") -> str:
    """The solver that ran the MPC step on ``engine``: the configured Python back end
    (``backend``) on the Python engine; on the C engine its own box-QP solver
    (``fmu/boxqp.c``, an exact active set on the two decoupled channels), whatever the
    back end setting says."""
    return SOLVERS["c"] if engine == "c" else SOLVERS[backend]


def run_timing(trajectories: Mapping[str, Trajectory], engine: str, backend: str = "daqp",
               ) -> dict[str, dict[str, Any]]:
    """The MPC step time (ms) as the runs measured it: ``qp_time`` of the MPC cases, the
    wall time of the guidance step on either engine.

    Returns the layout of [`time_mpc_backends()`][auvlab.studies.reproduce.time_mpc_backends]
    plus ``runs`` (these numbers, with the ``solver`` that ran them): on the Python engine
    the runs' numbers also fill the slot of the back end that ran them (``backend``), the
    other slot is not timed (NaN); on the C engine, whose own solver is neither, both
    slots are not timed."""
    times = np.concatenate([trajectories[c]["qp_time"] for c in MPC_CASES]) * 1e3
    nan = math.nan
    runs = {"median_ms": float(np.median(times)), "p95_ms": float(np.percentile(times, 95)),
            "steps": int(times.size),
            "failures": int(sum(trajectories[c].meta.get("qp_failures", 0)
                                for c in MPC_CASES)),
            "solver": run_solver(engine, backend), "source": f"the runs ({engine} engine)"}
    slot = backend if engine == "python" else None
    out: dict[str, dict[str, Any]] = {
        b: dict(runs) if b == slot else {
            "median_ms": nan, "p95_ms": nan, "steps": 0, "failures": 0, "solver": SOLVERS[b],
            "source": "not timed (auvlab reproduce --time-solvers)"}
        for b in ("daqp", "cvxpy")}
    out["agreement"] = {"max_abs_first_move_difference": nan}
    out["runs"] = runs
    return out


def compare_engines(case: str, scenario: Scenario, path: NaturalCubicSpline,
                    trajectory: Trajectory, engine: str,
                    duration: float | None = COMPARE_DURATION) -> dict[str, Any]:
    """Run ``case`` on the engine other than ``engine`` (for ``duration`` s, None = the
    whole case) and return the largest absolute differences from ``trajectory`` on their
    common time grid: over the positions (m) and per signal (``SOLVER_SIGNALS`` excluded,
    listed in ``not_compared``); ``whole_case`` says whether the span covers all of
    ``trajectory``.

    If the other engine is the C one and cannot be built here, the reason is returned
    instead of the numbers.
    """
    from auvlab.engine import EngineUnavailableError
    from auvlab.engine import simulate as run_on

    other = "python" if engine == "c" else "c"
    sc = scenario
    if duration is not None and duration < scenario.run.duration:
        sc = scenario.with_changes(run={"duration": duration})
    t0 = time.perf_counter()
    try:
        ref = run_on(sc, path, engine=other)
    except EngineUnavailableError as exc:
        return {"case": case, "engines": [engine, other], "available": False, "reason": str(exc)}
    seconds = time.perf_counter() - t0
    n = min(len(ref), len(trajectory))
    if not np.array_equal(ref.t[:n], trajectory.t[:n]):
        raise RuntimeError("the two engines sampled different time grids")
    diffs = {name: float(np.max(np.abs(ref[name][:n] - trajectory[name][:n]))) if n else 0.0
             for name in trajectory.names if name != "t" and name not in SOLVER_SIGNALS}
    return {"case": case, "engines": [engine, other], "available": True,
            "span_s": [0.0, float(ref.t[n - 1]) if n else 0.0], "samples": n,
            "whole_case": n == len(trajectory) == len(ref),
            "case_span_s": [0.0, float(trajectory.t[-1]) if len(trajectory) else 0.0],
            "not_compared": list(SOLVER_SIGNALS),
            "max_abs_position_difference_m": max(diffs[s] for s in _POSITION_SIGNALS),
            "max_abs_difference": max(diffs.values()),
            "worst_signal": max(diffs, key=lambda k: diffs[k]),
            "per_signal": diffs, "other_engine_wall_s": seconds}


def reproduce(
    *, seed: int = 0, fixed_path: bool = False, path: str = "ipso",
    duration: float | None = None, window_start: float = WINDOW_START,
    base: Scenario | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    on_case_done: Callable[[str, float], None] | None = None,
    on_stage: Callable[[str], None] | None = None,
    engine: str = "python", time_solvers: bool = False,
    compare_case: str | None = COMPARE_CASE, compare_duration: float | None = COMPARE_DURATION,
) -> Reproduction:
    """Run the six cases and judge the paper's claims.

    Args:
        seed: seed of the plan (``path="paper"``: the first of the PSO seeds).
        fixed_path: follow the documented fixed path instead of planning one.
        path: ``"ipso"`` (one IPSO plan, the default) or ``"paper"`` (the paper's path 1:
            of three PSO plans, the one of greatest curvature; ``auvlab.studies.paths``).
        duration: cap on each run (s); default the scenario's (the run ends at path end).
        window_start: start of the statistics window (s).
        base: the scenario the cases are derived from (gains, vehicle, waves...).
        progress: ``progress(case, t, duration)`` during each run.
        on_case_done: ``on_case_done(case, seconds)`` after each run.
        on_stage: ``on_stage(text)`` when a stage starts (planning, timing, comparing).
        engine: ``"python"`` (the reference) or ``"c"`` (the FMU's core, auvlab.engine).
        time_solvers: also time both Python MPC back ends on the states the MPC met
            (seconds); the step time the runs measured is in ``mpc_timing["runs"]``
            either way.
        compare_case: the case also run on the other engine (None: no comparison).
        compare_duration: how much of it (s; None = the whole case).

    Raises:
        ParameterError: for a bad engine, path, seed, compare case or duration (before
            any work).
    """
    from auvlab.engine import ENGINES
    from auvlab.engine import simulate as run_on

    if engine not in ENGINES:
        raise ParameterError("engine", engine, "'c' or 'python'")
    if compare_case is not None and compare_case not in PAPER_CASES:
        raise ParameterError("compare_case", compare_case, "one of " + ", ".join(PAPER_CASES))
    if compare_duration is not None and not compare_duration > 0:
        raise ParameterError("compare_duration", compare_duration, "a number of seconds > 0")
    if duration is not None:
        base = (base or Scenario()).with_changes(run={"duration": duration})
    stage = on_stage or (lambda text: None)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    stage("fixed path" if fixed_path else
          f"planning the path ({'3 PSO runs, the paper' if path == 'paper' else 'IPSO'}"
          f", seed {seed})")
    followed = choose_path(path, seed, fixed_path)
    timings["plan"] = time.perf_counter() - t0
    scenarios = paper_scenarios(followed.waypoints, base)
    spline = NaturalCubicSpline(followed.waypoints)
    trajectories: dict[str, Trajectory] = {}
    for case, sc in scenarios.items():
        t1 = time.perf_counter()
        cb = (lambda t, d, _c=case: progress(_c, t, d)) if progress else None
        trajectories[case] = run_on(sc, spline, progress=cb, engine=engine)
        trajectories[case].meta["engine"] = engine
        timings[case] = time.perf_counter() - t1
        if on_case_done:
            on_case_done(case, timings[case])
    t_end = min(float(tr.t[-1]) for tr in trajectories.values())
    window = (min(window_start, t_end / 2), t_end)  # short runs: the second half
    metrics, statistics = case_table(trajectories, window)
    reductions = mpc_reductions(metrics)
    timing = run_timing(trajectories, engine, scenarios["wave_mpc"].guidance.mpc.backend)
    if time_solvers:
        stage("timing both MPC back ends on the states the MPC met")
        t2 = time.perf_counter()
        timing = _time_on_runs(trajectories, scenarios["wave_mpc"]) | {"runs": timing["runs"]}
        timings["mpc_timing"] = time.perf_counter() - t2
    comparison: dict[str, Any] = {}
    if compare_case is not None:
        stage(f"running {compare_case} on the other engine")
        t3 = time.perf_counter()
        comparison = compare_engines(compare_case, scenarios[compare_case], spline,
                                     trajectories[compare_case], engine, compare_duration)
        timings["engine_comparison"] = time.perf_counter() - t3
    values = measurements(metrics, statistics, reductions, timing, window,
                          u_rd=scenarios["still_mpc"].run.u_rd)
    w = scenarios["wave_mpc"].waves
    waves = (f"{w.kind}, height {w.height:g} m, period {w.period:g} s, travelling at "
             f"{math.degrees(w.direction):g} deg" + (f", seed {w.seed}" if w.kind == "irregular"
                                                    else ""))
    return Reproduction(followed, window, trajectories, metrics, statistics, reductions,
                        timing, values, judge(values), waves, timings, engine, comparison)


def case_table(trajectories: Mapping[str, Trajectory], window: tuple[float, float],
               ) -> tuple[dict[str, dict[str, float]], dict[str, dict[str, float]]]:
    """Per case: ``case_metrics`` over the window (convergence band 0.1 m in still
    water, Delta_L in waves) plus the rudder statistics over the whole run
    (``<metric>_whole_run``) and the band used; and ``signal_statistics``."""
    metrics: dict[str, dict[str, float]] = {}
    statistics: dict[str, dict[str, float]] = {}
    for case, tr in trajectories.items():
        band = WAVE_CONVERGENCE_BAND if case.startswith("wave") else CONVERGENCE_BAND
        metrics[case] = case_metrics(tr, window, band=band, Delta_L=WAVE_BOUNDARY_LAYER)
        whole = case_metrics(tr, None, band=band, Delta_L=WAVE_BOUNDARY_LAYER)
        for key in ("ms_delta_s", "ms_delta_r", "is_delta_s", "is_delta_r"):
            metrics[case][f"{key}_whole_run"] = whole[key]
        metrics[case]["convergence_band"] = band
        statistics[case] = signal_statistics(tr, window)
    return metrics, statistics


REDUCTION_METRICS: tuple[str, ...] = (
    "ms_delta_s", "ms_delta_r", "is_delta_s", "is_delta_r",
    "ms_delta_s_whole_run", "ms_delta_r_whole_run", "is_delta_s_whole_run",
    "is_delta_r_whole_run", "rms_window_y_e", "rms_window_z_e", "propulsive_energy")
"""Metrics compared between MPC and each LOS case (percent, positive = MPC lower)."""


def mpc_reductions(metrics: Mapping[str, Mapping[str, float]],
                   ) -> dict[str, dict[str, float]]:
    """``<water>_<los> -> metric -> reduction_percent(MPC, LOS)`` in still water and in
    waves, against LOS-1 and LOS-2 (Sec. 5.3's comparison)."""
    out: dict[str, dict[str, float]] = {}
    for water in ("still", "wave"):
        for los in ("los1", "los2"):
            mpc, ref = metrics[f"{water}_mpc"], metrics[f"{water}_{los}"]
            out[f"{water}_{los}"] = {key: reduction_percent(mpc[key], ref[key])
                                     for key in REDUCTION_METRICS}
    return out


def _time_on_runs(trajectories: Mapping[str, Trajectory], sc_mpc: Scenario,
                  ) -> dict[str, dict[str, Any]]:
    states = [np.column_stack([trajectories[c][s] for s in ("y_e", "z_e", "theta_e", "psi_e")])
              for c in MPC_CASES]
    return time_mpc_backends(np.vstack(states)[::4], sc_mpc.guidance.mpc, sc_mpc.run.u_rd,
                             sc_mpc.run.guidance_period)
