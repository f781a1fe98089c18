"""Re-run the paper's path-following experiments (Sec. 5.2-5.3) and judge its claims.

[`reproduce()`][auvlab.studies.reproduce.reproduce] plans the reference path
(IPSO, seeded; or takes the documented fixed
path), runs the six cases of [`auvlab.studies.experiments`][auvlab.studies.experiments], computes
their metrics
([`auvlab.results.metrics`][auvlab.results.metrics]) and marks each claim of Sec. 5.2-5.3
reproduced or not,
with the numbers. The cases run on either engine ([`auvlab.engine`][auvlab.engine]: the
compiled C core or the Python reference); one case is also run on the other engine and
their largest difference reported. The MPC step time is taken from the runs themselves;
both MPC back ends are timed on the states the MPC actually met only when asked
(``time_solvers=True``, ``auvlab reproduce --time-solvers``).
[`write_outputs()`][auvlab.studies.reproduce.write_outputs] writes the figures, trajectories,
``results.json`` and
``results.md``.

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
import os
import platform
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvlab.errors import ParameterError
from auvlab.model.guidance.mpc import MPCGuidance
from auvlab.model.path import NaturalCubicSpline
from auvlab.results.io import save_figure, write_json, write_text
from auvlab.results.metrics import case_metrics, reduction_percent
from auvlab.results.trajectory import Trajectory
from auvlab.settings.scenario import DEFAULT_WAYPOINTS, MPCSettings, Scenario
from auvlab.studies.experiments import PAPER_CASES, WAVE_BOUNDARY_LAYER, paper_scenarios

WINDOW_START = 60.0  # s, start of the window of the rudder and RMS statistics
CONVERGENCE_BAND = 0.1  # m (and rad), still water
WAVE_CONVERGENCE_BAND = WAVE_BOUNDARY_LAYER  # m (and rad), in waves errors never settle in 0.1
PAPER_MS_REDUCTION = {"delta_s": 49.0, "delta_r": 46.0}  # %, Sec. 5.3
PAPER_IS_REDUCTION = {"delta_s": 73.0, "delta_r": 71.0}  # %, Sec. 5.3
PAPER_MPC_STEP_MS = 10.0  # ms, Sec. 6 (Matlab quadprog on an i5-3230M)
QUANTITATIVE_TOLERANCE = 15.0  # percentage points for "reproduced in number"
OVERSHOOT_TOLERANCE = 0.05  # m, "no overshoot" = below half the still-water band
# The paper's planner lets the path graze the seabed (N1 counts only samples inside it);
# the follower deviates by up to ~0.5 m in waves, so the reference keeps 1 m of water.
PATH_CLEARANCE = 1.0  # m
"""Smallest clearance (m) over the seabed that a planned path must keep to be followed."""


@dataclass(frozen=True)
class Claim:
    """One statement of the paper, what it says, what auvlab measured, and the verdict."""

    section: str
    statement: str
    paper: str
    measured: str
    # "yes", "yes (vs LOS-1 only)", "direction only" (right sign, number off), or "no"
    verdict: str


@dataclass
class Reproduction:
    """Everything [`reproduce()`][auvlab.studies.reproduce.reproduce] found."""

    path_source: str
    waypoints: list[list[float]]
    window: tuple[float, float]
    trajectories: dict[str, Trajectory]
    metrics: dict[str, dict[str, float]]
    reductions: dict[str, dict[str, float]]
    mpc_timing: dict[str, dict[str, float]]
    claims: list[Claim]
    wave_description: str = ""
    timings: dict[str, float] = field(default_factory=dict)
    engine: str = "python"
    engine_comparison: dict[str, Any] = field(default_factory=dict)


def planned_waypoints(seed: int) -> tuple[list[list[float]], str]:
    """IPSO waypoints with the paper's Sec. 5.1 settings and a clearance margin of
    [`PATH_CLEARANCE`][auvlab.studies.reproduce.PATH_CLEARANCE]; the fixed path if the plan is
    infeasible."""
    from auvlab.planning.planner import plan_path
    from auvlab.settings.planner import PlannerSettings

    plan = plan_path(PlannerSettings(clearance=PATH_CLEARANCE), seed=seed)
    if not (plan.feasible and plan.dense.feasible):
        return [list(p) for p in DEFAULT_WAYPOINTS], (
            f"fixed path (IPSO seed {seed} was infeasible: N1={plan.n1}, N2={plan.n2}, "
            f"dense N1={plan.dense.n1})")
    return plan.waypoints.tolist(), (
        f"IPSO plan, seed {seed}, clearance >= {PATH_CLEARANCE:g} m, length "
        f"{plan.length:.1f} m, max curvature {plan.max_curvature:.3f} 1/m")


def time_mpc_backends(states: np.ndarray, settings: MPCSettings, u_rd: float, T: float,
                      ) -> dict[str, dict[str, float]]:
    """Median and p95 step time (ms, building + solving) of each back end over ``states``
    (rows y_e, z_e, theta_e, psi_e), and the largest difference of their first moves."""
    out: dict[str, dict[str, float]] = {}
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
                        "failures": guidance.failures}
        moves[backend] = np.asarray(first)
    out["agreement"] = {"max_abs_first_move_difference": float(
        np.max(np.abs(moves["daqp"] - moves["cvxpy"])))}
    return out


#: Case run on both engines by default, and how much of it (s); None = the whole case.
COMPARE_CASE = "wave_mpc"
COMPARE_DURATION = 20.0
_POSITION_SIGNALS = ("xi", "eta", "zeta", "x_e", "y_e", "z_e", "xi_P", "eta_P", "zeta_P")


def run_timing(trajectories: Mapping[str, Trajectory], engine: str,
               ) -> dict[str, dict[str, float]]:
    """The MPC step time (ms) as the runs measured it (``qp_time`` of the MPC cases:
    wall time of the Python step, CPU time of the C step), in the layout of
    [`time_mpc_backends()`][auvlab.studies.reproduce.time_mpc_backends]; cvxpy is not timed."""
    times = np.concatenate([trajectories[c]["qp_time"] for c in ("still_mpc", "wave_mpc")]) * 1e3
    nan = math.nan
    return {"daqp": {"median_ms": float(np.median(times)),
                     "p95_ms": float(np.percentile(times, 95)), "steps": int(times.size),
                     "failures": int(sum(trajectories[c].meta.get("qp_failures", 0)
                                         for c in ("still_mpc", "wave_mpc"))),
                     "source": f"the runs ({engine} engine)"},
            "cvxpy": {"median_ms": nan, "p95_ms": nan, "steps": 0, "failures": 0,
                      "source": "not timed (auvlab reproduce --time-solvers)"},
            "agreement": {"max_abs_first_move_difference": nan}}


def compare_engines(case: str, scenario: Scenario, path: NaturalCubicSpline,
                    trajectory: Trajectory, engine: str,
                    duration: float | None = COMPARE_DURATION) -> dict[str, Any]:
    """Run ``case`` on the engine other than ``engine`` (for ``duration`` s, None = the
    whole case) and return the largest absolute differences from ``trajectory`` on their
    common time grid: over the positions (m) and per signal (``qp_time`` excluded).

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
             for name in trajectory.names if name not in ("t", "qp_time")}
    return {"case": case, "engines": [engine, other], "available": True,
            "span_s": [0.0, float(ref.t[n - 1]) if n else 0.0], "samples": n,
            "max_abs_position_difference_m": max(diffs[s] for s in _POSITION_SIGNALS),
            "max_abs_difference": max(diffs.values()),
            "worst_signal": max(diffs, key=lambda k: diffs[k]),
            "per_signal": diffs, "other_engine_wall_s": seconds}


def _fmt(x: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.{digits}f}"


def _lower_text(reduction: float) -> str:
    """'49.0 % lower' for a positive reduction, '12.0 % higher' for a negative one."""
    if not math.isfinite(reduction):
        return "n/a"
    word = "lower" if reduction >= 0 else "higher"
    return f"{_fmt_percent(abs(reduction))} % {word}"


def _fmt_percent(x: float) -> str:
    """A reduction in percent; ratios of two near-zero statistics are shown as a bound."""
    if math.isfinite(x) and abs(x) > 999.0:
        return "< -999" if x < 0 else "> 999"
    return _fmt(x, 1)


def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


def judge_claims(m: Mapping[str, Mapping[str, float]], red: Mapping[str, Mapping[str, float]],
                 timing: Mapping[str, Mapping[str, float]],
                 trajectories: Mapping[str, Trajectory], window: tuple[float, float],
                 ) -> list[Claim]:
    """Each claim of Sec. 5.2-5.3 (and the timing claim of Sec. 6) against the metrics."""
    claims: list[Claim] = []
    still = ("still_mpc", "still_los1", "still_los2")
    pos = ("y_e", "z_e")

    def conv(case: str) -> float:
        return max(m[case][f"convergence_time_{e}"] for e in pos)

    def over(case: str) -> float:
        return max(m[case][f"overshoot_{e}"] for e in pos)

    def worst(case: str) -> float:
        return max(m[case][f"max_abs_window_{e}"] for e in pos)

    w0 = f"{window[0]:.0f} s"
    claims.append(Claim(
        "5.2", "Still water: position and attitude errors are stabilised to zero with both "
        "guidance laws", "errors converge to 0",
        "; ".join(f"{c}: max |y_e|, |z_e| after {w0} = {worst(c):.3f} m" for c in still),
        _yes(all(math.isfinite(conv(c)) and worst(c) < CONVERGENCE_BAND for c in still))))
    claims.append(Claim(
        "5.2", "A small lookahead (LOS-1) is prone to overshoot",
        "LOS-1 overshoots more than LOS-2",
        f"overshoot before {w0}: LOS-1 {over('still_los1'):.3f} m, "
        f"LOS-2 {over('still_los2'):.3f} m",
        _yes(over("still_los1") > over("still_los2"))))
    claims.append(Claim(
        "5.2", "A large lookahead (LOS-2) converges slowly", "LOS-2 converges later than LOS-1",
        f"time to stay within {CONVERGENCE_BAND} m: LOS-1 {conv('still_los1'):.1f} s, "
        f"LOS-2 {conv('still_los2'):.1f} s", _yes(conv("still_los2") > conv("still_los1"))))
    claims.append(Claim(
        "5.2", "MPC: position errors converge faster than with LOS", "MPC converges first",
        f"MPC {conv('still_mpc'):.1f} s, LOS-1 {conv('still_los1'):.1f} s, "
        f"LOS-2 {conv('still_los2'):.1f} s",
        _yes(conv("still_mpc") < min(conv("still_los1"), conv("still_los2")))))
    claims.append(Claim(
        "5.2", "MPC: no overshoot", f"overshoot 0 (judged: < {OVERSHOOT_TOLERANCE} m)",
        f"MPC overshoot {over('still_mpc'):.3f} m (worst of y_e, z_e, before {w0})",
        _yes(over("still_mpc") < OVERSHOOT_TOLERANCE)))
    k_worst = max(float(max(np.max(trajectories[c]["k_theta"]), np.max(trajectories[c]["k_psi"])))
                  for c in ("still_mpc", "wave_mpc"))
    bound_ok = all(bool(np.all(np.abs(trajectories[c]["theta_ed"]) <= math.pi / 4 + 1e-9)
                        and np.all(np.abs(trajectories[c]["psi_ed"]) <= math.pi / 2 + 1e-9))
                   for c in ("still_mpc", "wave_mpc"))
    claims.append(Claim(
        "5.2", "MPC commands satisfy the bounds (36) and the stability condition (40)",
        "k_theta, k_psi <= 0; |theta_ed| <= pi/4, |psi_ed| <= pi/2",
        f"max(k_theta, k_psi) = {k_worst:.1e} rad; bounds {'met' if bound_ok else 'violated'}",
        _yes(k_worst <= 1e-9 and bound_ok)))
    speeds = {}
    for c in still:
        tr = trajectories[c].window(*window)
        speeds[c] = (float(np.median(tr["u_r"])), float(np.median(tr["u_F"])))
    claims.append(Claim(
        "5.2", "u_r and the target speed u_F converge to u_rd = 1 m/s", "u_r, u_F -> 1 m/s",
        "; ".join(f"{c}: median u_r {a:.3f}, u_F {b:.3f}" for c, (a, b) in speeds.items()),
        _yes(all(abs(a - 1) < 0.01 and abs(b - 1) < 0.02 for a, b in speeds.values()))))
    vw = max(float(np.max(np.abs(trajectories[c].window(*window)[sig])))
             for c in still for sig in ("v_r", "w_r"))
    claims.append(Claim(
        "5.2", "Sway and heave relative velocities converge and stay very small",
        "v_r, w_r small", f"max |v_r|, |w_r| after {w0}: {vw:.4f} m/s", _yes(vw < 0.05)))
    share = m["wave_mpc"]["boundary_layer_share"]
    claims.append(Claim(
        "5.3", "In waves the lateral and vertical errors (MPC) converge within the boundary "
        f"layer Delta_L = {WAVE_BOUNDARY_LAYER} m", "|y_e|, |z_e| < Delta_L",
        f"share of the window inside: {share:.1%}", _yes(share > 0.95)))
    for kind, paper_red, span in (("ms", PAPER_MS_REDUCTION, f"window from {w0}"),
                                  ("is", PAPER_IS_REDUCTION, "whole run")):
        word = "mean square" if kind == "ms" else "integral of square"
        for rudder, label in (("delta_s", "horizontal"), ("delta_r", "vertical")):
            key = f"{kind}_{rudder}" if kind == "ms" else f"{kind}_{rudder}_whole_run"
            vals = {los: red[los][key] for los in ("wave_los1", "wave_los2")}
            near = [name for name, v in (("LOS-1", vals["wave_los1"]),
                                         ("LOS-2", vals["wave_los2"]))
                    if abs(v - paper_red[rudder]) <= QUANTITATIVE_TOLERANCE]
            if len(near) == 2:
                verdict = "yes"
            elif near:
                verdict = f"yes (vs {near[0]} only)"  # the paper does not say which LOS
            else:
                verdict = "direction only" if all(v > 0 for v in vals.values()) else "no"
            claims.append(Claim(
                "5.3", f"MPC lowers the {word} of the {label} rudder angle vs LOS ({span})",
                f"{paper_red[rudder]:.0f} % lower",
                f"{_lower_text(vals['wave_los1'])} than LOS-1, "
                f"{_lower_text(vals['wave_los2'])} than LOS-2", verdict))
    fast, cvx = timing["daqp"]["median_ms"], timing["cvxpy"]["median_ms"]
    timed = [x for x in (fast, cvx) if math.isfinite(x)]
    cvx_text = f"cvxpy {cvx:.2f} ms" if math.isfinite(cvx) else "cvxpy not timed"
    claims.append(Claim(
        "6", "The MPC guidance step takes under 10 ms", f"< {PAPER_MPC_STEP_MS:.0f} ms (Matlab)",
        f"median: fast back end {fast:.3f} ms, {cvx_text}",
        _yes(bool(timed) and max(timed) < PAPER_MPC_STEP_MS)))
    return claims


def reproduce(
    *, seed: int = 0, fixed_path: bool = False, duration: float | None = None,
    window_start: float = WINDOW_START, base: Scenario | None = None,
    progress: Callable[[str, float, float], None] | None = None,
    on_case_done: Callable[[str, float], None] | None = None,
    engine: str = "python", time_solvers: bool = False,
    compare_case: str | None = COMPARE_CASE, compare_duration: float | None = COMPARE_DURATION,
) -> Reproduction:
    """Run the six cases and judge the paper's claims.

    Args:
        seed: seed of the IPSO plan of the path.
        fixed_path: follow the documented fixed path instead of planning one.
        duration: cap on each run (s); default the scenario's (the run ends at path end).
        window_start: start of the statistics window (s).
        base: the scenario the cases are derived from (gains, vehicle, waves...).
        progress: ``progress(case, t, duration)`` during each run.
        on_case_done: ``on_case_done(case, seconds)`` after each run.
        engine: ``"python"`` (the reference) or ``"c"`` (the FMU's core, auvlab.engine).
        time_solvers: time both MPC back ends on the states the MPC met (seconds);
            otherwise the step time is the one the runs measured.
        compare_case: the case also run on the other engine (None: no comparison).
        compare_duration: how much of it (s; None = the whole case).
    """
    from auvlab.engine import ENGINES
    from auvlab.engine import simulate as run_on

    if engine not in ENGINES:
        raise ParameterError("engine", engine, "'c' or 'python'")
    if compare_case is not None and compare_case not in PAPER_CASES:
        raise ParameterError("compare_case", compare_case, "one of " + ", ".join(PAPER_CASES))
    if compare_duration is not None and not compare_duration > 0:
        raise ParameterError("compare_duration", compare_duration, "a number of seconds > 0")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    if fixed_path:
        waypoints, source = [list(p) for p in DEFAULT_WAYPOINTS], "fixed path (params.py)"
    else:
        waypoints, source = planned_waypoints(seed)
    timings["plan"] = time.perf_counter() - t0
    if duration is not None:
        base = (base or Scenario()).with_changes(run={"duration": duration})
    scenarios = paper_scenarios(waypoints, base)
    path = NaturalCubicSpline(waypoints)
    trajectories: dict[str, Trajectory] = {}
    for case, sc in scenarios.items():
        t1 = time.perf_counter()
        cb = (lambda t, d, _c=case: progress(_c, t, d)) if progress else None
        trajectories[case] = run_on(sc, path, progress=cb, engine=engine)
        timings[case] = time.perf_counter() - t1
        if on_case_done:
            on_case_done(case, timings[case])
    t_end = min(float(tr.t[-1]) for tr in trajectories.values())
    window = (min(window_start, t_end / 2), t_end)  # short runs: the second half
    metrics: dict[str, dict[str, float]] = {}
    for case, tr in trajectories.items():
        band = WAVE_CONVERGENCE_BAND if case.startswith("wave") else CONVERGENCE_BAND
        metrics[case] = case_metrics(tr, window, band=band, Delta_L=WAVE_BOUNDARY_LAYER)
        whole = case_metrics(tr, None, band=band, Delta_L=WAVE_BOUNDARY_LAYER)
        for key in ("ms_delta_s", "ms_delta_r", "is_delta_s", "is_delta_r"):
            metrics[case][f"{key}_whole_run"] = whole[key]
        metrics[case]["convergence_band"] = band
    reductions: dict[str, dict[str, float]] = {}
    for water in ("still", "wave"):
        for los in ("los1", "los2"):
            mpc, ref = metrics[f"{water}_mpc"], metrics[f"{water}_{los}"]
            reductions[f"{water}_{los}"] = {
                key: reduction_percent(mpc[key], ref[key])
                for key in ("ms_delta_s", "ms_delta_r", "is_delta_s", "is_delta_r",
                            "ms_delta_s_whole_run", "ms_delta_r_whole_run",
                            "is_delta_s_whole_run", "is_delta_r_whole_run",
                            "rms_window_y_e", "rms_window_z_e", "propulsive_energy")}
    if time_solvers:
        mpc_states = []
        for case in ("still_mpc", "wave_mpc"):
            tr = trajectories[case]
            mpc_states.append(np.column_stack([tr[s] for s in
                                               ("y_e", "z_e", "theta_e", "psi_e")]))
        t2 = time.perf_counter()
        sc_mpc = scenarios["wave_mpc"]
        timing = time_mpc_backends(np.vstack(mpc_states)[::4], sc_mpc.guidance.mpc,
                                   sc_mpc.run.u_rd, sc_mpc.run.guidance_period)
        timings["mpc_timing"] = time.perf_counter() - t2
    else:
        timing = run_timing(trajectories, engine)
    comparison: dict[str, Any] = {}
    if compare_case is not None:
        t3 = time.perf_counter()
        comparison = compare_engines(compare_case, scenarios[compare_case], path,
                                     trajectories[compare_case], engine, compare_duration)
        timings["engine_comparison"] = time.perf_counter() - t3
    claims = judge_claims(metrics, reductions, timing, trajectories, window)
    w = scenarios["wave_mpc"].waves
    waves = (f"{w.kind}, height {w.height:g} m, period {w.period:g} s, travelling at "
             f"{math.degrees(w.direction):g} deg" + (f", seed {w.seed}" if w.kind == "irregular"
                                                    else ""))
    return Reproduction(source, [list(map(float, p)) for p in waypoints], window,
                        trajectories, metrics, reductions, timing, claims, waves, timings,
                        engine, comparison)


# ----------------------------------------------------------------------------- report
ROW_METRICS: tuple[tuple[str, str, int], ...] = (
    ("convergence_band", "convergence band (m)", 1),
    ("convergence_time_y_e", "t_conv y_e (s)", 1),
    ("convergence_time_z_e", "t_conv z_e (s)", 1),
    ("overshoot_y_e", "overshoot y_e (m)", 3),
    ("overshoot_z_e", "overshoot z_e (m)", 3),
    ("rms_y_e", "RMS y_e after conv. (m)", 4),
    ("rms_z_e", "RMS z_e after conv. (m)", 4),
    ("rms_psi_e", "RMS psi_e after conv. (rad)", 4),
    ("rms_theta_e", "RMS theta_e after conv. (rad)", 4),
    ("boundary_layer_share", "share in boundary layer 0.5 m", 3),
    ("ms_delta_s", "MS delta_s (rad^2)", 6),
    ("ms_delta_r", "MS delta_r (rad^2)", 6),
    ("is_delta_s", "IS delta_s (rad^2 s)", 5),
    ("is_delta_r", "IS delta_r (rad^2 s)", 5),
    ("is_delta_s_whole_run", "IS delta_s, whole run (rad^2 s)", 4),
    ("is_delta_r_whole_run", "IS delta_r, whole run (rad^2 s)", 4),
    ("propulsive_energy", "propulsive energy (J)", 1),
    ("qp_failures", "QP failures", 0),
    ("final_time", "run length (s)", 1),
)


def markdown_report(r: Reproduction) -> str:
    """The Markdown table of every case beside the paper's figures, and the claims."""
    lines = ["# auvlab reproduce: the paper's Sec. 5.2-5.3", "",
             f"Path: {r.path_source}. Statistics window: {r.window[0]:.0f} s to "
             f"{r.window[1]:.1f} s (the paper does not state its window). Convergence: first time "
             f"after which |e| stays within the band ({CONVERGENCE_BAND} m still water, "
             f"{WAVE_CONVERGENCE_BAND} m in waves). Waves: {r.wave_description}. "
             "MS = mean square, IS = integral of square.", "",
             "## Cases", "", "| metric | " + " | ".join(PAPER_CASES) + " |",
             "|---|" + "---|" * len(PAPER_CASES)]
    for key, label, digits in ROW_METRICS:
        cells = [_fmt(r.metrics[c][key], digits) for c in PAPER_CASES]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "## MPC against LOS (reduction in percent, positive = MPC lower)", "",
              "| quantity | paper (waves) | waves vs LOS-1 | waves vs LOS-2 | still vs LOS-1 |"
              " still vs LOS-2 |", "|---|---|---|---|---|---|"]
    paper = {"ms_delta_s": "49", "ms_delta_r": "46", "is_delta_s_whole_run": "73",
             "is_delta_r_whole_run": "71"}
    for key in r.reductions["wave_los1"]:
        lines.append(f"| {key} | {paper.get(key, '-')} | "
                     + " | ".join(_fmt_percent(r.reductions[c][key]) for c in
                                  ("wave_los1", "wave_los2", "still_los1", "still_los2"))
                     + " |")
    f, c = r.mpc_timing["daqp"], r.mpc_timing["cvxpy"]
    lines += ["", "## MPC step time (build + solve, on the states met in the runs)", ""]
    if math.isfinite(c["median_ms"]):
        lines += ["| back end | median (ms) | p95 (ms) | paper |", "|---|---|---|---|",
                  f"| fast (exact active set) | {f['median_ms']:.4f} | {f['p95_ms']:.4f} "
                  "| < 10 |",
                  f"| cvxpy (Parameters, CLARABEL) | {c['median_ms']:.3f} | {c['p95_ms']:.3f} "
                  "| < 10 |",
                  "", "Largest difference of the two back ends' first moves: "
                  f"{r.mpc_timing['agreement']['max_abs_first_move_difference']:.2e} rad."]
    else:
        lines += ["| back end | median (ms) | p95 (ms) | paper |", "|---|---|---|---|",
                  f"| fast, as measured in the runs ({r.engine} engine) | "
                  f"{f['median_ms']:.4f} | {f['p95_ms']:.4f} | < 10 |",
                  "", "The back ends were not timed separately (run with --time-solvers)."]
    lines += ["", "## Engines", "", engine_text(r),
              "", "## Claims", "", "| sec. | claim | paper | measured | reproduced |",
              "|---|---|---|---|---|"]
    for cl in r.claims:
        cells = (cl.section, cl.statement, cl.paper, cl.measured, cl.verdict)
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += ["", f"Rudder reductions within {QUANTITATIVE_TOLERANCE:.0f} percentage points of "
              "the paper's (against either lookahead) count as reproduced; the right sign but a "
              "number further off is 'direction only'. Nothing was tuned to match.", ""]
    return "\n".join(lines)


def engine_text(r: Reproduction) -> str:
    """One paragraph: which engine ran the cases and how far the other one was."""
    cmp_ = r.engine_comparison
    head = f"The cases ran on the {r.engine} engine."
    if not cmp_:
        return head + " No case was run on the other engine."
    other = cmp_["engines"][1]
    if not cmp_.get("available"):
        return head + f" The {other} engine could not run {cmp_['case']}: {cmp_['reason']}"
    return (head + f" {cmp_['case']} was also run on the {other} engine over "
            f"{cmp_['span_s'][0]:g}-{cmp_['span_s'][1]:g} s ({cmp_['samples']} samples): "
            "largest difference of the positions "
            f"{cmp_['max_abs_position_difference_m']:.2e} m, of any signal "
            f"{cmp_['max_abs_difference']:.2e} ({cmp_['worst_signal']}; qp_time not "
            "compared).")


def results_json(r: Reproduction) -> dict[str, Any]:
    return {
        "path": {"source": r.path_source, "waypoints": r.waypoints},
        "window": list(r.window),
        "cases": r.metrics,
        "reductions_percent": r.reductions,
        "mpc_timing": r.mpc_timing,
        "claims": [asdict(c) for c in r.claims],
        "meta": {c: tr.meta for c, tr in r.trajectories.items()},
        "engine": r.engine,
        "engine_comparison": r.engine_comparison,
        "wall_time_s": r.timings,
    }


def write_outputs(r: Reproduction, out: str | Path, *, figures: bool = True) -> list[Path]:
    """Figures (PNG, unless ``figures=False``), trajectories (CSV), results.json and
    results.md in ``out``.

    Where processes can be forked (Linux, no other Python threads), the Fig. 4 and
    rudder figures are drawn in a forked child while this process draws Fig. 3 and writes
    the tables, so on two cores the figures cost about half their serial time; if the
    child fails, its figures are drawn here. The files are the same either way."""
    out = Path(out)
    written: list[Path] = []
    child = None
    if figures:
        child = _start_figure_child(r, out, _CHILD_FIGURES)
        names = [n for n in FIGURES if child is None or n not in _CHILD_FIGURES]
        written += _draw_figures(r, out, names)
    for case, tr in r.trajectories.items():
        written.append(tr.to_csv(out / "trajectories" / f"{case}.csv"))
    written.append(write_json(out / "results.json", results_json(r)))
    written.append(write_text(out / "results.md", markdown_report(r)))
    if child is not None:
        child.join()
        if child.exitcode != 0:  # draw them here after all
            _draw_figures(r, out, _CHILD_FIGURES)
        written += [out / FIGURES[n][0] for n in _CHILD_FIGURES]
    return written


#: zlib level of the PNGs (1: fastest; files about 10 % larger than the default 6).
PNG_COMPRESSION = 1
#: The figures of a reproduction: name -> (file, dpi).
FIGURES: dict[str, tuple[str, int]] = {
    "fig3": ("fig3_still_water.png", 80),
    "fig4": ("fig4_waves.png", 80),
    "rudder": ("rudder_statistics.png", 90),
}
_CHILD_FIGURES: tuple[str, ...] = ("fig4", "rudder")


def _draw_figures(r: Reproduction, out: Path, names: Sequence[str]) -> list[Path]:
    from auvlab.viz.follow import case_figure, rudder_bar_figure

    path = NaturalCubicSpline(r.waypoints)
    written = []
    for name in names:
        if name == "rudder":
            fig = rudder_bar_figure({c: r.metrics[c] for c in PAPER_CASES},
                                    "Rudder statistics over the window")
        else:
            water, title = (("still", "Still water (cf. Fig. 3)") if name == "fig3"
                            else ("wave", "1 m wave (cf. Fig. 4)"))
            cases = {c: r.trajectories[c] for c in
                     (f"{water}_mpc", f"{water}_los1", f"{water}_los2")}
            fig = case_figure(cases, path, title)
        file, dpi = FIGURES[name]
        written.append(save_figure(fig, out / file, dpi=dpi,
                                   pil_kwargs={"compress_level": PNG_COMPRESSION}))
    return written


def _figure_child(r: Reproduction, out: Path, names: Sequence[str]) -> None:
    try:
        _draw_figures(r, out, names)
    except BaseException:  # noqa: BLE001 - the parent redraws; a child never prints
        sys.exit(1)
    sys.exit(0)


def _start_figure_child(r: Reproduction, out: Path, names: Sequence[str]) -> Any:
    """A forked process drawing ``names`` (started), or None where fork is unavailable
    or unwise: not Linux, one core, or other Python threads running (a notebook kernel,
    say), whose locks a forked child could inherit held."""
    import threading

    if (platform.system() != "Linux" or (os.cpu_count() or 1) < 2
            or threading.active_count() > 1):
        return None
    import multiprocessing

    try:
        import auvlab.viz.follow  # noqa: F401 - imported once, before the fork

        proc = multiprocessing.get_context("fork").Process(
            target=_figure_child, args=(r, out, tuple(names)), daemon=True)
        proc.start()
    except (OSError, ValueError, RuntimeError):
        return None
    return proc


def write_figures(r: Reproduction, out: str | Path) -> list[Path]:
    """The Fig. 3 / Fig. 4 figures and the rudder statistics (PNG) in ``out``."""
    return _draw_figures(r, Path(out), list(FIGURES))
