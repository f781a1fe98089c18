"""``auvlab reproduce``: the paper's Sec. 5.2-5.3 experiments with one command."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from auvlab.experiments import PAPER_CASES


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce", help="re-run the paper's path-following experiments (Sec. 5.2-5.3)",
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from auvlab.params import Scenario, load_scenario
    from auvlab.reproduce import markdown_report, reproduce, write_outputs

    base = load_scenario(args.config) if args.config else Scenario()
    if args.duration is not None:
        base = base.with_changes(run={"duration": args.duration})  # validated here
    start = time.perf_counter()
    n = len(PAPER_CASES)
    done: list[str] = []

    def on_case_done(case: str, seconds: float) -> None:
        done.append(case)
        print(f"[{len(done)}/{n}] {case:<11s} {seconds:5.1f} s", file=sys.stderr, flush=True)

    print(f"auvlab reproduce: planning the path (seed {args.seed}) and running {n} cases",
          file=sys.stderr, flush=True)
    result = reproduce(seed=args.seed, fixed_path=args.fixed_path, base=base,
                       on_case_done=on_case_done)
    files = write_outputs(result, args.out)
    print(markdown_report(result))
    verdicts = [c.verdict for c in result.claims]
    print(f"wrote {len(files)} files to {args.out}/ in {time.perf_counter() - start:.1f} s; "
          f"claims reproduced: {sum(v.startswith('yes') for v in verdicts)} of {len(verdicts)} "
          f"({verdicts.count('direction only')} in direction only)", file=sys.stderr)
    return 0
