"""``auvlab fmu``: build the closed-loop FMU or one of its parts (``build``) and
co-simulate it against the Python reference (``cosim``), FMI 2.0 or 3.0.

Results (the paths written, the deviation tables, validation problems) go to stdout;
diagnostics (a failed compilation) to stderr through logging. A bad ``$CC``, ``--out``,
``--scenario`` or ``--case`` and options that would have no effect are refused with exit
code 2 before anything is built.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

from auvlab.cli.common import EXIT_FAILED, EXIT_OK, prepare_output_dir, reading_settings
from auvlab.errors import ParameterError
from auvlab.fmu.build import FMI_VERSIONS
from auvlab.fmu.models import MODELS

if TYPE_CHECKING:
    from auvlab.settings.scenario import Scenario

log = logging.getLogger("auvlab.cli.fmu")

#: ``cosim --step`` values when none is given (s).
DEFAULT_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0)


def add_parser(subparsers: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register ``fmu`` with its sub-subcommands on the dispatcher's ``subparsers``."""
    parser = subparsers.add_parser(
        "fmu", parents=parents,
        help="build / co-simulate the FMI 2.0 or 3.0 co-simulation FMU (C, libc + libm)",
        description="Build the closed loop (or its plant or controller part) as an FMI 2.0 "
                    "or FMI 3.0 co-simulation FMU with the system C compiler ($CC, split "
                    "into words as make does, else gcc), or co-simulate it with fmpy "
                    "against the Python reference.")
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])
    sub = parser.add_subparsers(dest="fmu_command", metavar="ACTION")

    build = sub.add_parser("build", parents=parents,
                           help="compile and zip <modelIdentifier>.fmu",
                           description="Compile and zip <modelIdentifier>.fmu (FMI 3.0: "
                                       "<modelIdentifier>_fmi3.fmu) into --out; prints its "
                                       "path.")
    build.add_argument("--out", type=Path, default=Path("."),
                       help="folder to write the .fmu into (default: current folder)")
    build.add_argument("--part", choices=tuple(MODELS), default="closed-loop",
                       help="which FMU: the whole loop (default), the plant (vehicle + "
                            "waves) or the controller (target, guidance, ADSMC)")
    build.add_argument("--case", help="start values of this paper case (on top of "
                                      "--scenario when both are given)")
    build.add_argument("--scenario", type=Path,
                       help="start values from this scenario TOML file")
    build.add_argument("--fmi", choices=FMI_VERSIONS, default="2.0",
                       help="FMI version (default: %(default)s; 3.0 from the same C core)")
    build.add_argument("--validate", action="store_true",
                       help="also run fmpy's validate_fmu on the result")
    build.set_defaults(func=_build)

    cosim = sub.add_parser(
        "cosim", parents=parents,
        help="co-simulate the closed-loop FMU with fmpy against the Python reference",
        description="Build the closed-loop FMU, run each case with fmpy.simulate_fmu and with "
                    "the Python simulator, print the worst deviation of every signal and "
                    "write the reference (CSV + options file) in the FMI cross-check layout. "
                    "With --parts: couple the plant and controller FMUs instead.")
    cosim.add_argument("--case", action="append", dest="cases", metavar="CASE",
                       help="a paper case (repeatable; default: all six, with --parts "
                            "wave_mpc)")
    cosim.add_argument("--out", type=Path, default=Path("results/fmu"),
                       help="folder for the FMU and the cross-check files "
                            "(default: %(default)s)")
    cosim.add_argument("--fmi", choices=FMI_VERSIONS, default="2.0",
                       help="FMI version of the FMU to co-simulate (default: %(default)s)")
    cosim.add_argument("--all-signals", action="store_true",
                       help="list every signal, not only the worst few per case "
                            "(not with --parts)")
    cosim.add_argument("--parts", action="store_true",
                       help="couple the plant and controller FMUs with a fixed-step master "
                            "and print the coupling error per communication step H against "
                            "the monolithic FMU and the Python reference")
    cosim.add_argument("--scheme", choices=("jacobi", "gauss-seidel", "both"), default=None,
                       help="--parts: coupling scheme (default: both)")
    cosim.add_argument("--step", action="append", type=float, dest="steps", metavar="H",
                       help="--parts: communication step H in s, a divisor or multiple of "
                            "run.guidance_period (repeatable; default "
                            + " ".join(f"{h:g}" for h in DEFAULT_STEPS) + ")")
    cosim.add_argument("--duration", type=float,
                       help="--parts: simulated time in s (default: the case's duration)")
    cosim.set_defaults(func=_cosim)


def _check_compiler() -> None:
    """Refuse a bad ``$CC`` (ParameterError naming CC) before any work."""
    from auvlab.fmu.build import compiler_command

    compiler_command()


def _scenario(args: argparse.Namespace) -> Scenario | None:
    """The Scenario of ``--scenario`` / ``--case`` (None: the default scenario)."""
    from auvlab.settings.scenario import read_toml, scenario_from_mapping
    from auvlab.studies.experiments import PAPER_CASES, paper_scenario

    if args.case is not None and args.case not in PAPER_CASES:
        raise ParameterError("--case", args.case, "one of " + ", ".join(PAPER_CASES))
    base = None
    if args.scenario is not None:
        with reading_settings(args.scenario, "--scenario"):
            base = scenario_from_mapping(read_toml(args.scenario, "--scenario"))
    return paper_scenario(args.case, base=base) if args.case else base


def _build(args: argparse.Namespace) -> int:
    from auvlab.fmu.build import FMUBuildError, build_fmu

    _check_compiler()
    sc = _scenario(args)
    spec = MODELS[args.part](sc)
    out = prepare_output_dir(args.out)
    try:
        path = build_fmu(spec, out, fmi_version=args.fmi)
    except FMUBuildError as exc:
        log.error("auvlab fmu build: %s", exc)
        return EXIT_FAILED
    print(f"wrote {path}")
    if args.validate:
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(path))
        for p in problems:
            print(f"  problem: {p}")
        if problems:
            return EXIT_FAILED
        print("  fmpy.validate_fmu: no problems")
    return EXIT_OK


def _cosim(args: argparse.Namespace) -> int:
    from auvlab.fmu.build import FMUBuildError, build_fmu
    from auvlab.fmu.closed_loop import closed_loop_spec
    from auvlab.fmu.cosim import cosim_case
    from auvlab.studies.experiments import PAPER_CASES

    cases = args.cases or list(PAPER_CASES)
    for c in cases:
        if c not in PAPER_CASES:
            raise ParameterError("--case", c, "one of " + ", ".join(PAPER_CASES))
    if args.parts:
        if args.all_signals:
            raise ParameterError("--all-signals", True, "only without --parts (the parts "
                                 "table has one row per scheme and step)")
        _check_compiler()
        out = prepare_output_dir(args.out)
        return _cosim_parts(args, args.cases or ["wave_mpc"], out)
    for option, value in (("--step", args.steps), ("--duration", args.duration),
                          ("--scheme", args.scheme)):
        if value is not None:
            shown = value[0] if isinstance(value, list) else value
            raise ParameterError(option, shown, "only with --parts")
    _check_compiler()
    out = prepare_output_dir(args.out)
    try:
        fmu = build_fmu(closed_loop_spec(), out, fmi_version=args.fmi)
    except FMUBuildError as exc:
        log.error("auvlab fmu cosim: %s", exc)
        return EXIT_FAILED
    print(f"FMU: {fmu}")
    all_ok = True
    for case in cases:
        r = cosim_case(case, out, fmu_path=fmu)
        all_ok = all_ok and r.ok
        verdict = "OK" if r.ok else "MISMATCH"
        print(f"\n{case}: {verdict}  samples python {len(r.reference)} / fmu {len(r.fmu)}  "
              f"time python {r.python_seconds:.2f} s / fmu {r.fmu_seconds:.3f} s "
              f"({r.python_seconds / max(r.fmu_seconds, 1e-9):.0f}x)")
        devs = sorted((d for d in r.deviations if d.tolerance is not None),
                      key=lambda d: d.worst / (d.tolerance or 1e-300), reverse=True)
        shown = devs if args.all_signals else devs[:8]
        print(f"  {'signal':14s} {'worst |dev|':>12s} {'at t (s)':>9s} {'tolerance':>10s}")
        for d in shown:
            mark = "" if d.ok else "  <-- exceeds"
            print(f"  {d.name:14s} {d.worst:12.3e} {d.time:9.1f} {d.tolerance:10.1e}{mark}")
        if not args.all_signals:
            print(f"  ... {len(devs) - len(shown)} more within tolerance (--all-signals)")
        for f in r.files:
            print(f"  wrote {f}")
    return EXIT_OK if all_ok else EXIT_FAILED


def _cosim_parts(args: argparse.Namespace, cases: list[str], out: Path) -> int:
    from auvlab.fmu.build import FMUBuildError
    from auvlab.fmu.master import (
        SCHEMES,
        build_parts,
        check_options,
        coupling_errors,
        with_duration,
    )
    from auvlab.studies.experiments import paper_scenario

    steps = args.steps or list(DEFAULT_STEPS)
    schemes = list(SCHEMES) if args.scheme in (None, "both") else [args.scheme]
    scenarios = {}
    for case in cases:  # every option checked before the first build
        sc = paper_scenario(case)
        if args.duration is not None:
            sc = with_duration(sc, args.duration)
        for scheme in schemes:
            for h in steps:
                check_options(scheme, h, sc.run.guidance_period, sc.run.duration)
        scenarios[case] = sc
    for case, sc in scenarios.items():
        try:
            fmus = build_parts(sc, out, fmi_version=args.fmi)
        except FMUBuildError as exc:
            log.error("auvlab fmu cosim: %s", exc)
            return EXIT_FAILED
        print(f"{case}: plant {fmus.plant}, controller {fmus.controller}, "
              f"monolithic {fmus.closed_loop}; {sc.run.duration:g} s")
        rows = coupling_errors(fmus, sc, steps, schemes)
        print(f"  {'scheme':13s} {'H (s)':>7s} {'pos vs FMU (m)':>15s} {'att vs FMU (rad)':>17s} "
              f"{'pos vs Python (m)':>18s} {'samples':>8s}  end")
        for r in rows:
            print(f"  {r.scheme:13s} {r.step:7.4g} {r.position_fmu:15.3e} {r.attitude_fmu:17.3e} "
                  f"{r.position_python:18.3e} {r.samples:8d}  {r.stop_reason}")
            if r.divergence:
                log.warning("%s, %s, H = %g s: %s", case, r.scheme, r.step, r.divergence)
    return EXIT_OK
