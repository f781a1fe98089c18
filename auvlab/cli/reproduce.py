"""``auvlab reproduce``: the paper's Sec. 5.2-5.3 experiments with one command."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from auvlab.cli.common import (
    EXIT_DIVERGED,
    EXIT_FAILED,
    EXIT_OK,
    CLIError,
    add_engine_option,
    add_figures_option,
    check_input_file,
    choose_engine,
    path_option,
    prepare_output_dir,
    reading_settings,
    writing_results,
)
from auvlab.studies.experiments import PAPER_CASES

log = logging.getLogger("auvlab.cli.reproduce")

#: Files written at the top of --out (none may be a folder there).
OUTPUT_FILES = ("results.json", "results.md", "fig3_still_water.png", "fig4_waves.png",
                "rudder_statistics.png")

EPILOG = """\
output: results.md (also printed on stdout), results.json, trajectories/<case>.csv and,
unless --no-figures, fig3_still_water.png, fig4_waves.png, rudder_statistics.png in --out
(formats and units: docs/results.md). Progress and notes go to stderr (-q: none).

exit codes: 0 the cases ran and were judged (claims not reproduced are a finding, listed
in the report, not a failure); 1 with --strict, when a claim is not reproduced (a verdict
other than 'yes' / 'yes (vs LOS-k only)'), or when the results could not be written (a
full disk); 2 bad input, an unwritable --out included
(nothing was run); 3 a case diverged (results written); 130 interrupted.
"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser],
               parents: list[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "reproduce", parents=parents,
        help="re-run the paper's path-following experiments (Sec. 5.2-5.3)",
        description="Plan the path (IPSO, seeded; or the paper's path 1), run the six "
        "still-water and wave cases with MPC, LOS-1 and LOS-2, and write figures, "
        "trajectories, results.json and a Markdown table that marks each of the paper's "
        "claims reproduced or not.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=path_option, default=Path("results"),
                   help="output folder (default: results/); checked writable before any work")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the path plan (default 0); with --path paper the first of "
                        "the three PSO seeds seed..seed+2")
    p.add_argument("--path", choices=("ipso", "paper"), default="ipso",
                   help="ipso: one IPSO plan (default); paper: the paper's path 1, the PSO "
                        "plan of greatest max curvature among three runs (Sec. 5.2)")
    p.add_argument("--fixed-path", action="store_true",
                   help="follow the documented fixed 6-waypoint path instead of planning one")
    p.add_argument("--duration", type=float, default=None,
                   help="cap on each run in seconds (default: until the path end, <= 200 s)")
    p.add_argument("--config", type=path_option, default=None,
                   help="TOML of scenario overrides applied to every case (gains, vehicle...)")
    add_engine_option(p)
    add_figures_option(p)
    p.add_argument("--time-solvers", action="store_true",
                   help="also time both Python MPC back ends (daqp, cvxpy) on the states the "
                        "MPC met (adds seconds); the step time measured in the runs, by the "
                        "solver that ran them, is reported either way")
    p.add_argument("--compare-case", choices=(*PAPER_CASES, "none"), default="wave_mpc",
                   help="case also run on the other engine, its largest difference reported "
                        "in results.md (default wave_mpc; none = skip)")
    p.add_argument("--compare-duration", type=float, default=0.0, metavar="SECONDS",
                   help="how much of that case to compare, from its start (default 0 = the "
                        "whole case, about a second on the python engine)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 if any claim is not reproduced (default: exit 0, the verdicts "
                        "are the result)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from auvlab.cli.common import discard_stale_figures
    from auvlab.errors import ParameterError, check_int
    from auvlab.settings.scenario import Scenario, load_scenario
    from auvlab.studies.report import FIGURES, markdown_report, write_outputs
    from auvlab.studies.reproduce import reproduce

    base = Scenario()
    if args.config is not None:
        config = check_input_file(args.config, "--config")
        with reading_settings(config, "--config"):
            base = load_scenario(config)
    if args.duration is not None:
        base = base.with_changes(run={"duration": args.duration})  # validated here
    if not args.compare_duration >= 0:
        raise ParameterError("--compare-duration", args.compare_duration,
                             "a number of seconds >= 0 (0 = the whole case)")
    check_int("--seed", args.seed, 0)
    if args.fixed_path and args.path == "paper":
        raise CLIError("--fixed-path and --path paper exclude each other (the fixed path is "
                       "not planned); give one")
    out = prepare_output_dir(args.out, "--out", files=OUTPUT_FILES)
    engine = choose_engine(args)
    start = time.perf_counter()
    n = len(PAPER_CASES)
    done: list[str] = []

    def on_case_done(case: str, seconds: float) -> None:
        done.append(case)
        took = f"{seconds:5.1f} s" if seconds >= 1.0 else f"{seconds * 1e3:5.0f} ms"
        log.info("[%d/%d] %-11s %s", len(done), n, case, took)

    log.info("auvlab reproduce: %d cases on the %s engine", n, engine)
    result = reproduce(seed=args.seed, fixed_path=args.fixed_path, path=args.path, base=base,
                       on_case_done=on_case_done, engine=engine,
                       on_stage=lambda text: log.info("%s", text),
                       time_solvers=args.time_solvers,
                       compare_case=None if args.compare_case == "none" else args.compare_case,
                       compare_duration=args.compare_duration or None)
    log.info("writing the results to %s/", out)
    with writing_results(out, "--out"):  # a full disk: exit 1 naming the folder
        files = write_outputs(result, out, figures=not args.no_figures)
        if args.no_figures:
            discard_stale_figures(out, [name for name, _ in FIGURES.values()], "--no-figures",
                                  log)
    print(markdown_report(result))
    claims = result.claims
    direction = sum(c.verdict == "direction only" for c in claims)
    print(f"wrote {len(files)} files to {out}/ in {time.perf_counter() - start:.1f} s; "
          f"claims reproduced: {sum(c.reproduced for c in claims)} of {len(claims)} "
          f"({direction} in direction only)")
    if result.diverged:
        for case in result.diverged:
            tr = result.trajectories[case]
            log.error("%s diverged: %s", case,
                      tr.meta.get("divergence") or tr.meta.get("stop_reason"))
        return EXIT_DIVERGED
    if args.strict and not all(c.reproduced for c in claims):
        log.warning("--strict: %d claim(s) not reproduced",
                    sum(not c.reproduced for c in claims))
        return EXIT_FAILED
    return EXIT_OK
