"""``auvlab plan``: IPSO-SP / PSO path planning over the seabed of eq. (58).

    auvlab plan                          # IPSO, 3 runs (seeds 0..2) -> results/plan/
    auvlab plan --method pso --seed 7 --runs 5 --config my.toml
    auvlab plan --compare                # PSO vs IPSO x every initialisation, 20 seeds

Writes ``plan.json`` (best path's waypoints, its fitness, L, N1, N2, max curvature,
fitness history and dense re-check, the settings, every run's numbers and the statistics)
and ``plan.png`` (Fig. 2-style). ``--compare`` writes ``compare.md`` and ``compare.json``.
The TOML file holds PlannerSettings fields at top level (a ``[seabed]`` table for hills);
unknown keys are errors naming the key. Each run's line, the statistics (or the
comparison table) and the files written go to stdout; progress to stderr.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from pathlib import Path
from typing import Any

from auvlab.cli.common import (
    EXIT_OK,
    add_figures_option,
    check_input_file,
    discard_stale_figures,
    path_option,
    prepare_output_dir,
    reading_settings,
    writing_results,
)
from auvlab.errors import check_int
from auvlab.planning.planner import PlanBatch, PlanResult, plan_many
from auvlab.results.io import save_figure, write_json, write_text
from auvlab.settings.planner import (
    INITIALISATIONS,
    METHODS,
    PlannerSettings,
    settings_from_mapping,
    settings_to_mapping,
)
from auvlab.settings.scenario import read_toml
from auvlab.studies.planner_comparison import PAPER_MEAN_FITNESS, compare, markdown_table

log = logging.getLogger("auvlab.cli.plan")

#: Most runs one command starts (``--runs``; with ``--compare`` each is run six times).
MAX_RUNS = 1000


def add_parser(subparsers: Any,
               parents: list[argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Register ``auvlab plan`` on the dispatcher's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser("plan", parents=parents,
                              help="plan a path with IPSO-SP or PSO (Sec. 2, 5.1)",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--method", choices=METHODS, default=None,
                   help="optimiser (default: ipso, or the config's)")
    p.add_argument("--init", choices=INITIALISATIONS, default=None,
                   help="swarm initialisation (default: lateral, or the config's)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--runs", type=int, default=None,
                   help="number of runs, seeds seed..seed+runs-1 (default 3; 20 with --compare; "
                        f"at most {MAX_RUNS})")
    p.add_argument("--out", type=path_option, default=Path("results/plan"),
                   help="output folder (default results/plan)")
    p.add_argument("--config", type=path_option, default=None,
                   help="TOML file of PlannerSettings overrides")
    p.add_argument("--compare", action="store_true",
                   help="statistics report: PSO and IPSO for every initialisation")
    add_figures_option(p)
    p.set_defaults(func=run)
    return p


def load_settings(config: Path | None, method: str | None = None,
                  init: str | None = None) -> PlannerSettings:
    """PlannerSettings from a TOML file of overrides, then the command-line choices."""
    overrides = {k: v for k, v in (("method", method), ("init", init)) if v is not None}
    if config is None:
        return settings_from_mapping(overrides)
    path = check_input_file(config, "--config")
    with reading_settings(path, "--config"):
        return settings_from_mapping(read_toml(path, "--config") | overrides)


def _run_record(r: PlanResult) -> dict[str, Any]:
    return {"seed": r.seed, "fitness": r.fitness, "L": r.length, "N1": r.n1, "N2": r.n2,
            "max_curvature": r.max_curvature, "feasible": r.feasible,
            "dense": dataclasses.asdict(r.dense) | {"feasible": r.dense.feasible},
            "initial_fitness": r.initial_fitness, "evaluations": r.evaluations,
            "reinitialisations": r.reinitialisations,
            "waypoints": r.waypoints.tolist(), "history": r.history.tolist()}


def plan_record(batch: PlanBatch, settings: PlannerSettings) -> dict[str, Any]:
    """The JSON written by ``auvlab plan``."""
    best = batch.best
    return {
        "method": settings.method,
        "best_seed": best.seed,
        "waypoints": best.waypoints.tolist(),
        "fitness": best.fitness, "L": best.length, "N1": best.n1, "N2": best.n2,
        "max_curvature": best.max_curvature,
        "dense": dataclasses.asdict(best.dense) | {"feasible": best.dense.feasible},
        "history": best.history.tolist(),
        "settings": settings_to_mapping(settings),
        "statistics": dataclasses.asdict(batch.statistics),
        "paper_mean_fitness": PAPER_MEAN_FITNESS[settings.method],
        "runs": [_run_record(r) for r in batch.results],
    }


def _line(r: PlanResult, i: int, n: int, prefix: str = "") -> str:
    dense = "ok" if r.dense.feasible else f"N1={r.dense.n1} N2={r.dense.n2}"
    return (f"{prefix}run {i + 1}/{n} seed {r.seed}: F = {r.fitness:.2f}  L = {r.length:.2f} m"
            f"  N1 = {r.n1}  N2 = {r.n2}  max curvature = {r.max_curvature:.4f} 1/m"
            f"  dense re-check {dense} (clearance {r.dense.min_clearance:+.3f} m)")


def run(args: argparse.Namespace) -> int:
    """Plan, print one result line per run and the statistics, write the files."""
    settings = load_settings(args.config, args.method, args.init)
    runs = args.runs if args.runs is not None else (20 if args.compare else 3)
    check_int("--runs", runs, 1, MAX_RUNS)
    check_int("--seed", args.seed, 0)
    seeds = list(range(args.seed, args.seed + runs))
    files = ("compare.md", "compare.json") if args.compare else ("plan.json", "plan.png")
    out = prepare_output_dir(args.out, "--out", files=files)
    if args.compare:
        return _run_compare(settings, seeds, out)
    log.info("auvlab plan: %s, init %s, %d run(s), N_PSO = %d, G_g = %d",
             settings.method.upper(), settings.init, runs, settings.n_particles,
             settings.generations)
    clock = [time.perf_counter()]

    def progress(i: int, r: PlanResult) -> None:
        now = time.perf_counter()
        print(_line(r, i, runs), flush=True)  # each run's numbers are results
        log.debug("run %d took %.2f s", i + 1, now - clock[0])
        clock[0] = now

    batch = plan_many(settings, seeds, progress=progress)
    s = batch.statistics
    print(f"fitness mean {s.mean:.2f}  median {s.median:.2f}  min {s.min:.2f}  max {s.max:.2f}"
          f"  (paper mean {PAPER_MEAN_FITNESS[settings.method]:.1f}); feasible "
          f"{100 * s.feasible_share:.0f} % at d_omega, {100 * s.dense_feasible_share:.0f} % "
          f"dense")
    with writing_results(out):
        json_path = write_json(out / "plan.json", plan_record(batch, settings))
        if args.no_figures:
            discard_stale_figures(out, ["plan.png"], "--no-figures", log)
            print(f"wrote {json_path}")
            return EXIT_OK
        from auvlab.viz.planning import plot_plans

        fig = plot_plans(batch.results, settings, highlight=batch.best)
        png_path = save_figure(fig, out / "plan.png", dpi=110)
    print(f"wrote {json_path} and {png_path}")
    return EXIT_OK


def _run_compare(settings: PlannerSettings, seeds: list[int], out: Path) -> int:
    n = len(seeds)
    log.info("auvlab plan --compare: PSO and IPSO x %s; %d seeds (%d..%d)",
             ", ".join(INITIALISATIONS), n, seeds[0], seeds[-1])
    clock = [time.perf_counter()]

    def progress(method: str, init: str, i: int, r: PlanResult) -> None:
        now = time.perf_counter()
        log.info("%s  [%.2f s]", _line(r, i, n, prefix=f"{method.upper():4s} {init:7s} "),
                 now - clock[0])
        clock[0] = now

    rows = compare(settings, seeds, progress=progress)
    table = markdown_table(rows)
    header = (f"# PSO vs IPSO (eq. 14 fitness, {n} seeds {seeds[0]}..{seeds[-1]})\n\n"
              f"N_PSO = {settings.n_particles}, G_g = {settings.generations}, "
              f"V_max = {settings.v_max:g}, lateral spread {settings.init_spread:g} m, "
              f"clearance {settings.clearance:g} m. Paper (Sec. 5.1): PSO 151.2, IPSO 141.4."
              "\n\n")
    print(table)
    with writing_results(out):
        md = write_text(out / "compare.md", header + table)
        js = write_json(out / "compare.json", {
            "seeds": seeds, "settings": settings_to_mapping(settings),
            "paper_mean_fitness": PAPER_MEAN_FITNESS,
            "rows": [{"method": r.method, "init": r.init,
                      "statistics": dataclasses.asdict(r.batch.statistics),
                      "fitness": [x.fitness for x in r.batch.results]} for r in rows]})
    print(f"wrote {md} and {js}")
    return EXIT_OK
