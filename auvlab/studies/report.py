"""The report of a reproduction: ``results.md``, ``results.json``, the trajectories (CSV)
and the figures (PNG).

Takes a ``Reproduction`` (``auvlab.studies.reproduce``) as it is; computes nothing that
the verdicts depend on. The file formats and units are described in docs/results.md.
"""

from __future__ import annotations

import math
import os
import platform
import sys
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from auvlab.model.path import NaturalCubicSpline
from auvlab.results.io import save_figure, write_json, write_text
from auvlab.results.metrics import metric_unit
from auvlab.studies.claims import (
    CONVERGENCE_BAND,
    PAPER_IS_REDUCTION,
    PAPER_MPC_STEP_MS,
    PAPER_MS_REDUCTION,
    QUANTITATIVE_TOLERANCE,
    WAVE_CONVERGENCE_BAND,
    measurement_unit,
    percent_text,
)
from auvlab.studies.experiments import PAPER_CASES

if TYPE_CHECKING:
    from auvlab.studies.reproduce import Reproduction

#: Version of the layout of results.json (bumped when keys move or change meaning).
RESULTS_FORMAT = 3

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
"""Rows of the cases table of results.md: metric, label (with its unit), digits."""


def _fmt(x: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.{digits}f}"


def path_text(r: Reproduction) -> str:
    """One sentence: which path was followed (method, seed, its max curvature)."""
    p = r.path
    seed = "" if p.seed is None else f", seed {p.seed}"
    how = {"fixed": "--fixed-path", "ipso": "--path ipso",
           "paper": "--path paper (the paper's path 1: the greatest curvature of the PSO "
                    "runs)"}[p.choice]
    return (f"Path followed: {p.method.upper() if p.method != 'fixed' else 'fixed'}"
            f"{seed}, max curvature {p.max_curvature:.4f} 1/m (spline sampled every "
            f"d_omega = {p.d_omega:g}); chosen by {how}.")


def markdown_report(r: Reproduction) -> str:
    """The Markdown table of every case beside the paper's figures, and the claims."""
    lines = ["# auvlab reproduce: the paper's Sec. 5.2-5.3", "",
             f"Path: {r.path_source}. Statistics window: {r.window[0]:.0f} s to "
             f"{r.window[1]:.1f} s (the paper does not state its window). Convergence: first time "
             f"after which |e| stays within the band ({CONVERGENCE_BAND} m still water, "
             f"{WAVE_CONVERGENCE_BAND} m in waves). Waves: {r.wave_description}. "
             "MS = mean square, IS = integral of square.", "", path_text(r), "",
             "## Cases", "", "| metric | " + " | ".join(PAPER_CASES) + " |",
             "|---|" + "---|" * len(PAPER_CASES)]
    for key, label, digits in ROW_METRICS:
        cells = [_fmt(r.metrics[c][key], digits) for c in PAPER_CASES]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", "## MPC against LOS (reduction in percent, positive = MPC lower)", "",
              "| quantity | paper (waves) | waves vs LOS-1 | waves vs LOS-2 | still vs LOS-1 |"
              " still vs LOS-2 |", "|---|---|---|---|---|---|"]
    paper = {f"ms_{d}": f"{v:.0f}" for d, v in PAPER_MS_REDUCTION.items()} | {
        f"is_{d}_whole_run": f"{v:.0f}" for d, v in PAPER_IS_REDUCTION.items()}
    for key in r.reductions["wave_los1"]:
        lines.append(f"| {key} | {paper.get(key, '-')} | "
                     + " | ".join(percent_text(r.reductions[c][key]) for c in
                                  ("wave_los1", "wave_los2", "still_los1", "still_los2"))
                     + " |")
    lines += ["", "## MPC step time", "", step_time_text(r), "",
              "| solver | median (ms) | p95 (ms) | steps | paper |", "|---|---|---|---|---|"]
    rows = [("runs", f"in the runs ({r.engine} engine)")]
    if _timed_separately(r):
        rows += [(b, "timed on the states the MPC met") for b in ("daqp", "cvxpy")]
    for key, where in rows:
        t = r.mpc_timing[key]
        lines.append(f"| {t['solver']}, {where} | {t['median_ms']:.3g} | {t['p95_ms']:.3g} | "
                     f"{t['steps']} | < {PAPER_MPC_STEP_MS:g} |")
    lines += ["", "## Engines", "", engine_text(r),
              "", "## Claims", "", "| sec. | claim | paper | measured | reproduced |",
              "|---|---|---|---|---|"]
    for cl in r.claims:
        row = (cl.section, cl.statement, cl.paper, cl.measured, cl.verdict)
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |")
    lines += ["", f"Rudder reductions within {QUANTITATIVE_TOLERANCE:.0f} percentage points of "
              "the paper's (against either lookahead) count as reproduced; the right sign but a "
              "number further off is 'direction only'. Nothing was tuned to match. Each claim's "
              "comparisons and thresholds are in results.json (claims[].judged_on) and in "
              "auvlab.studies.claims.", ""]
    return "\n".join(lines)


def _timed_separately(r: Reproduction) -> bool:
    """Whether both Python back ends were timed (``--time-solvers``)."""
    return all(math.isfinite(r.mpc_timing[b]["median_ms"]) for b in ("daqp", "cvxpy"))


def step_time_text(r: Reproduction) -> str:
    """One paragraph: what the step times are and which solvers they belong to."""
    text = ("Wall time of the guidance step (building and solving the QP of eq. 43), "
            "median and 95th percentile over the steps of the MPC cases. ")
    if _timed_separately(r):
        agreement = r.mpc_timing["agreement"]["max_abs_first_move_difference"]
        return text + ("Both Python back ends were also timed on every fourth state the MPC "
                       "met; the largest difference of their first moves: "
                       f"{agreement:.2e} rad.")
    return text + ("The Python back ends were not timed separately (run with "
                   "--time-solvers).")


def engine_text(r: Reproduction) -> str:
    """One paragraph: which engine ran the cases and how far the other one was."""
    cmp_ = r.engine_comparison
    head = f"The cases ran on the {r.engine} engine."
    if not cmp_:
        return head + " No case was run on the other engine."
    other = cmp_["engines"][1]
    if not cmp_.get("available"):
        return head + f" The {other} engine could not run {cmp_['case']}: {cmp_['reason']}"
    span = (f"{cmp_['span_s'][0]:g}-{cmp_['span_s'][1]:g} s, "
            + ("the whole case" if cmp_["whole_case"] else
               f"of the case's {cmp_['case_span_s'][0]:g}-{cmp_['case_span_s'][1]:g} s"))
    return (head + f" {cmp_['case']} was also run on the {other} engine over {span} "
            f"({cmp_['samples']} samples): largest difference of the positions "
            f"{cmp_['max_abs_position_difference_m']:.2e} m, of any signal "
            f"{cmp_['max_abs_difference']:.2e} ({cmp_['worst_signal']}; "
            f"{' and '.join(cmp_['not_compared'])} not compared: each engine's own solver "
            "and clock).")


def results_units(r: Reproduction) -> dict[str, Any]:
    """The ``units`` entry of results.json: the unit of every number, by section."""
    case_keys = dict.fromkeys(k for m in r.metrics.values() for k in m)
    return {
        "path": {"waypoints": "m", "followed.max_curvature": "1/m",
                 "followed.curvature_d_omega": "", "followed.runs[].max_curvature": "1/m",
                 "followed.runs[].fitness": "m"},
        "window": "s",
        "cases": {k: metric_unit(k) for k in case_keys},
        "reductions_percent": "%",
        "mpc_timing": {"median_ms": "ms", "p95_ms": "ms", "steps": "", "failures": "",
                       "max_abs_first_move_difference": "rad"},
        "measurements": {k: measurement_unit(k) for k in r.measurements},
        "engine_comparison": {"span_s": "s", "case_span_s": "s",
                              "max_abs_position_difference_m": "m",
                              "max_abs_difference": "unit of worst_signal",
                              "per_signal": "unit of each signal (trajectory CSV)",
                              "other_engine_wall_s": "s"},
        "wall_time_s": "s",
    }


def results_json(r: Reproduction) -> dict[str, Any]:
    """The content of results.json (docs/results.md describes every key)."""
    return {
        "path": {"source": r.path_source, "waypoints": r.waypoints,
                 "followed": r.path.record()},
        "window": list(r.window),
        "cases": r.metrics,
        "reductions_percent": r.reductions,
        "mpc_timing": r.mpc_timing,
        "claims": [asdict(c) for c in r.claims],
        "meta": {c: tr.meta for c, tr in r.trajectories.items()},
        "engine": r.engine,
        "engine_comparison": r.engine_comparison,
        "wall_time_s": r.timings,
        "measurements": r.measurements,
        "units": results_units(r),
        "format": {"version": RESULTS_FORMAT,
                   "nonfinite": "strict JSON; inf, -inf and NaN as the strings 'Infinity', "
                                "'-Infinity', 'NaN' (auvlab.results.io.read_json)"},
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
