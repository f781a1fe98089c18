"""``auvlab reproduce``: the paper's Sec. 5.2-5.3 experiments with one command."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from auvlab.cli.common import add_engine_option, add_figures_option, choose_engine
from auvlab.studies.experiments import PAPER_CASES


def add_parser(sub: argparse._SubParsersAction,
               parents: list[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "reproduce", parents=parents,
        help="re-run the paper's path-following experiments (Sec. 5.2-5.3)",
        description="Plan the path (IPSO, seeded), run the six still-water and wave cases "
        "with MPC, LOS-1 and LOS-2, and write figures, trajectories, results.json and a "
        "Markdown table that marks each of the paper's claims reproduced or not.")
    p.add_argument("--out", type=Path, default=Path("results"),
                   help="output folder (default: results/)")
    p.add_argument("--seed", type=int, default=0, help="seed of the IPSO path plan (default 0)")
    p.add_argument("--fixed-path", action="store_true",
                   help="follow the documented fixed 6-waypoint path instead of planning one")
    p.add_argument("--duration", type=float, default=None,
                   help="cap on each run in seconds (default: until the path end, <= 200 s)")
    p.add_argument("--config", type=Path, default=None,
                   help="TOML of scenario overrides applied to every case (gains, vehicle...)")
    add_engine_option(p)
    add_figures_option(p)
    p.add_argument("--time-solvers", action="store_true",
                   help="also time both MPC back ends (fast, cvxpy) on the states the MPC "
                        "met (adds seconds); default: the step time measured in the runs")
    p.add_argument("--compare-case", choices=(*PAPER_CASES, "none"), default="wave_mpc",
                   help="case also run on the other engine, its largest difference reported "
                        "in results.md (default wave_mpc; none = skip)")
    p.add_argument("--compare-duration", type=float, default=20.0, metavar="SECONDS",
                   help="how much of that case to compare (default 20 s; 0 = the whole case)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from auvlab.errors import ParameterError
    from auvlab.settings.scenario import Scenario, load_scenario
    from auvlab.studies.reproduce import markdown_report, reproduce, write_outputs

    base = load_scenario(args.config) if args.config else Scenario()
    if args.duration is not None:
        base = base.with_changes(run={"duration": args.duration})  # validated here
    if not args.compare_duration >= 0:
        raise ParameterError("--compare-duration", args.compare_duration,
                             "a number of seconds >= 0 (0 = the whole case)")
    engine = choose_engine(args)
    start = time.perf_counter()
    n = len(PAPER_CASES)
    done: list[str] = []

    def on_case_done(case: str, seconds: float) -> None:
        done.append(case)
        print(f"[{len(done)}/{n}] {case:<11s} {seconds:5.1f} s", file=sys.stderr, flush=True)

    print(f"auvlab reproduce: planning the path (seed {args.seed}) and running {n} cases "
          f"on the {engine} engine", file=sys.stderr, flush=True)
    result = reproduce(seed=args.seed, fixed_path=args.fixed_path, base=base,
                       on_case_done=on_case_done, engine=engine,
                       time_solvers=args.time_solvers,
                       compare_case=None if args.compare_case == "none" else args.compare_case,
                       compare_duration=args.compare_duration or None)
    files = write_outputs(result, args.out, figures=not args.no_figures)
    print(markdown_report(result))
    verdicts = [c.verdict for c in result.claims]
    print(f"wrote {len(files)} files to {args.out}/ in {time.perf_counter() - start:.1f} s; "
          f"claims reproduced: {sum(v.startswith('yes') for v in verdicts)} of {len(verdicts)} "
          f"({verdicts.count('direction only')} in direction only)", file=sys.stderr)
    return 0
