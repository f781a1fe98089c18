"""``auvlab sweep``: MPC vs LOS over many seas, model uncertainties and gains.

    auvlab sweep --samples 32 --seed 1 --out results/sweep            # all local cores
    auvlab sweep --config sweep.toml --out results/sweep --workers 1  # serially
    auvlab sweep --config sweep.toml --out results/sweep --scheduler tcp://host:8786

Re-running into the same folder computes only the missing cases (docs/sweep.md), on the
engine the folder was started with. Exit codes (docs/guarantees.md): 0 complete (failed
cases are recorded in the table), 1 the sweep stopped before completing (the output
folder could not be written, e.g. a full disk; the Dask cluster had no worker), 2 bad
input, the folder is in use by another sweep or holds rows of the other engine, or the
scheduler did not answer (nothing run), 130 interrupted by SIGINT, 143 by SIGTERM
(finished cases kept).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import TextIO

from auvlab.cli.common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_TERMINATED,
    CLIError,
    add_engine_option,
    add_figures_option,
    choose_engine,
    is_quiet,
    prepare_output_dir,
    stale_note,
    verbosity,
)
from auvlab.studies.sweep.backends import (
    MissingDependencyError,
    NoWorkersError,
    SchedulerUnreachableError,
    WorkerLostError,
    make_backend,
)
from auvlab.studies.sweep.engine import EngineMismatchError, SweepProgress, run_sweep
from auvlab.studies.sweep.folder import FolderLock, OutputWriteError, SweepLockedError
from auvlab.studies.sweep.lifetime import Terminated, terminate_as_interrupt
from auvlab.studies.sweep.spec import default_spec, load_sweep

log = logging.getLogger("auvlab.cli.sweep")


def add_parser(subparsers: argparse._SubParsersAction,  # type: ignore[type-arg]
               parents: list[argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Register the ``sweep`` subcommand."""
    p = subparsers.add_parser(
        "sweep", parents=parents,
        help="robustness study: MPC vs LOS over sampled seas and uncertainties",
        description="Run a paired sweep (every sampled environment with each guidance "
                    "variant) and write into DIR: sweep.csv (one row per case), "
                    "sweep.parquet (the same, typed; when pyarrow is installed), "
                    "timing.csv, sweep.json (the definition and the engine), summary.md, "
                    "distributions.png and robustness.png. Resumes into an existing DIR "
                    "(same engine).")
    p.add_argument("--config", metavar="TOML", help="sweep definition (docs/sweep.md); "
                   "default: irregular seas 0.5-1.5 m, 4-8 s, any direction, "
                   "hydro_scale 0.8-1.2; MPC, LOS 5 m, LOS 15 m")
    p.add_argument("--samples", type=int, metavar="N", help="random environments "
                   "(overrides the file; default 8)")
    p.add_argument("--seed", type=int, metavar="S", help="sampling seed (overrides the file)")
    p.add_argument("--duration", type=float, metavar="SECONDS",
                   help="run.duration of every case (overrides the file); without "
                        "[metrics] window in the file, the metrics are taken from "
                        "min(20 s, SECONDS / 2) on")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local processes (default: all cores; 1 = serial in this process; "
                        "with --dask: workers of the local Dask cluster)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--dask", action="store_true", help="run on a local Dask cluster")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the Dask cluster whose scheduler is at ADDRESS "
                            "(tcp://host:port; 10 s to connect)")
    p.add_argument("--dashboard", metavar="ADDRESS",
                   help="with --dask: serve Dask's dashboard at ADDRESS (e.g. "
                        "127.0.0.1:8787); default none")
    p.add_argument("--retry-failed", action="store_true",
                   help="recompute cases recorded as failed")
    p.add_argument("--no-report", action="store_true",
                   help="skip the report (summary.md and its two figures; those of an "
                        "earlier run in DIR are deleted)")
    add_figures_option(p)
    add_engine_option(p)
    p.add_argument("--case-timeout", type=float, metavar="SECONDS",
                   help="a case running longer is recorded as failed and the sweep goes on")
    p.add_argument("--batch-size", type=int, metavar="N",
                   help="cases per pool/Dask task (default: automatic, docs/sweep.md)")
    p.set_defaults(func=run)
    return p  # type: ignore[no-any-return]


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class ProgressLine:
    """Progress on ``stream``: on a terminal a bar redrawn in place with the rate and the
    ETA; otherwise a plain line every 10 % and for every failure."""

    WIDTH = 28

    def __init__(self, stream: TextIO | None = None, tty: bool | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.last_decile = -1
        self.last_draw = 0.0

    def text(self, p: SweepProgress) -> str:
        computed = p.done - p.reused
        remaining = p.total - p.done
        rate = 60.0 * computed / p.elapsed if p.elapsed > 0 and computed else 0.0
        eta = _clock(remaining / rate * 60.0) if rate > 0 and remaining else "-"
        return (f"{p.done}/{p.total} cases ({100 * p.done / max(p.total, 1):.0f} %), "
                f"{rate:.0f} cases/min, ETA {eta}, {p.reused} reused, {p.errors} failed, "
                f"{_clock(p.elapsed)} elapsed")

    def __call__(self, p: SweepProgress) -> None:
        failed = p.last is not None and p.last.status != "ok"
        if self.tty:
            now = time.monotonic()
            if now - self.last_draw < 0.1 and not failed and p.done != p.total:
                return  # redraw at most 10 times a second
            self.last_draw = now
            fill = int(self.WIDTH * p.done / max(p.total, 1))
            bar = "#" * fill + "." * (self.WIDTH - fill)
            self.stream.write(f"\r\033[Ksweep [{bar}] " + self.text(p))
            if failed and p.last is not None:
                self.stream.write(f"\n  case {p.last.case_id} failed: {p.last.error}\n")
        else:
            decile = 10 * p.done // max(p.total, 1)
            if decile != self.last_decile or failed or p.done == p.total:
                self.last_decile = decile
                self.stream.write("sweep: " + self.text(p) + "\n")
            if failed and p.last is not None:
                self.stream.write(f"  case {p.last.case_id} failed: {p.last.error}\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _report(out: Path, rows: list[dict[str, str]], *, report: bool,
            figures: bool) -> list[Path]:
    """Write the report the options ask for; the report files of an earlier run that this
    one does not write are deleted (they would describe another table), with one note on
    stderr. Returns the paths written."""
    from auvlab.studies.sweep import report as rep

    before = [name for name in rep.REPORT_FILES if (out / name).is_file()]
    if report:
        paths = rep.write_report(out, rows, figures=figures)  # deletes what it did not draw
        why = "--no-figures" if not figures else "no sampled axis of the robustness study"
    else:
        paths = []
        rep.remove_stale_report(out)
        why = "--no-report"
    removed = [name for name in before if not (out / name).exists()]
    if removed:
        log.info("%s", stale_note(why, removed, out))
    return paths


def run(args: argparse.Namespace) -> int:
    """Run the sweep the options describe; the exit codes are in the module docstring."""
    spec = load_sweep(args.config) if args.config else default_spec(samples=8, seed=0)
    spec = spec.with_overrides(samples=args.samples, seed=args.seed, duration=args.duration)
    if args.dashboard is not None and not args.dask:
        raise CLIError("--dashboard needs --dask (a remote cluster has its own)")
    verbose = verbosity(args) > 0
    try:
        backend = make_backend(args.workers, dask=args.dask, scheduler=args.scheduler,
                               timeout=args.case_timeout, batch_size=args.batch_size,
                               dashboard_address=args.dashboard,
                               log_level=logging.INFO if verbose else logging.ERROR)
    except MissingDependencyError as exc:
        raise CLIError(str(exc)) from None
    engine = choose_engine(args)
    out = prepare_output_dir(args.out)
    from auvlab.studies.sweep.worker import make_evaluator

    line = None if is_quiet(args) else ProgressLine()
    start = time.perf_counter()
    try:
        with terminate_as_interrupt(), FolderLock(out):
            try:
                outcome = run_sweep(spec, out, backend=backend, progress=line,
                                    retry_failed=args.retry_failed,
                                    evaluate=make_evaluator(engine), engine=engine)
            finally:
                if line:
                    line.close()
            paths = _report(out, outcome.rows, report=not args.no_report,
                            figures=not args.no_figures)
    except (SweepLockedError, SchedulerUnreachableError, EngineMismatchError) as exc:
        raise CLIError(str(exc)) from None
    except (OutputWriteError, NoWorkersError, WorkerLostError) as exc:
        log.error("auvlab sweep: %s", exc)
        return EXIT_FAILED
    except KeyboardInterrupt as exc:
        how = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
        log.warning("auvlab sweep: %s; finished cases are in %s, run the same command "
                    "again to resume", how, out / "sweep.csv")
        return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED
    if outcome.stale:
        log.warning("auvlab sweep: %d row(s) of a different sweep definition were moved to "
                    "%s", outcome.stale, out / "sweep.stale.csv")
    log.info("auvlab sweep: %d cases (%d computed, %d reused, %d failed) in %s on %s, %s "
             "engine", len(outcome.rows), outcome.computed, outcome.reused, outcome.errors,
             _clock(time.perf_counter() - start), backend.name, engine)
    print(outcome.csv_path)
    if outcome.parquet_path is not None:
        print(outcome.parquet_path)
    for path in paths:
        print(path)
    return EXIT_OK
