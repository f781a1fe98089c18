"""``auvlab fmu``: build the closed-loop FMU (``build``) and co-simulate it against the
Python reference (``cosim``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from auvlab.fmu.models import MODELS


def _default_model() -> str:
    return "closed_loop" if "closed_loop" in MODELS else "oscillator"


def add_parser(subparsers: argparse._SubParsersAction,
               parents: list[argparse.ArgumentParser]) -> None:
    """Register ``fmu`` with its sub-subcommands on the dispatcher's ``subparsers``."""
    parser = subparsers.add_parser(
        "fmu", parents=parents,
        help="build / co-simulate the FMI 2.0 co-simulation FMU (C, libc + libm)",
        description="Build the closed loop as an FMI 2.0 co-simulation FMU with the system "
                    "C compiler, or co-simulate it with fmpy against the Python reference.")
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])
    sub = parser.add_subparsers(dest="fmu_command", metavar="ACTION")

    build = sub.add_parser("build", parents=parents,
                           help="compile and zip <modelIdentifier>.fmu")
    build.add_argument("--out", type=Path, default=Path("."),
                       help="folder to write the .fmu into (default: current folder)")
    build.add_argument("--model", choices=sorted(MODELS), default=_default_model(),
                       help="which model to export (default: %(default)s)")
    build.add_argument("--case", help="closed loop: start values of this paper case")
    build.add_argument("--scenario", type=Path,
                       help="closed loop: start values from this scenario TOML file")
    build.add_argument("--fmi", choices=("2.0", "3.0"), default="2.0",
                       help="FMI version (default: %(default)s; 3.0 from the same C core)")
    build.add_argument("--part", choices=("closed-loop", "plant", "controller"),
                       default="closed-loop",
                       help="closed loop: which FMU -- the whole loop (default), the plant "
                            "(vehicle + waves) or the controller (target, guidance, ADSMC)")
    build.add_argument("--validate", action="store_true",
                       help="also run fmpy's validate_fmu on the result")
    build.set_defaults(func=_build)

    cosim = sub.add_parser(
        "cosim", parents=parents,
        help="co-simulate the closed-loop FMU with fmpy against the Python reference",
        description="Build the closed-loop FMU, run each case with fmpy.simulate_fmu and with "
                    "the Python simulator, print the worst deviation of every signal and "
                    "write the reference (CSV + options file) in the FMI cross-check layout.")
    cosim.add_argument("--case", action="append", dest="cases", metavar="CASE",
                       help="a paper case (repeatable; default: all six)")
    cosim.add_argument("--out", type=Path, default=Path("results/fmu"),
                       help="folder for the FMU and the cross-check files "
                            "(default: %(default)s)")
    cosim.add_argument("--fmi", choices=("2.0", "3.0"), default="2.0",
                       help="FMI version of the FMU to co-simulate (default: %(default)s)")
    cosim.add_argument("--all-signals", action="store_true",
                       help="list every signal, not only the worst few per case")
    cosim.add_argument("--parts", action="store_true",
                       help="couple the plant and controller FMUs with a fixed-step master "
                            "and print the coupling error per communication step H against "
                            "the monolithic FMU and the Python reference")
    cosim.add_argument("--scheme", choices=("jacobi", "gauss-seidel", "both"), default="both",
                       help="--parts: coupling scheme (default: %(default)s)")
    cosim.add_argument("--step", action="append", type=float, dest="steps", metavar="H",
                       help="--parts: communication step H in s, a divisor or multiple of "
                            "run.T (repeatable; default 0.01 0.02 0.05 0.1 0.2 0.5 1)")
    cosim.add_argument("--duration", type=float,
                       help="--parts: simulated time in s (default: the case's duration)")
    cosim.set_defaults(func=_cosim)


def _build(args: argparse.Namespace) -> int:
    from auvlab.fmu.build import FMUBuildError, build_fmu

    if args.model == "closed_loop" and (args.case or args.scenario):
        from auvlab.fmu.closed_loop import closed_loop_spec
        from auvlab.settings.scenario import load_scenario
        from auvlab.studies.experiments import paper_scenario

        base = load_scenario(args.scenario) if args.scenario else None
        sc = paper_scenario(args.case, base=base) if args.case else base
        spec = closed_loop_spec(sc)
    else:
        sc = None
        spec = MODELS[args.model]()
    if args.part != "closed-loop":
        from auvlab.errors import ParameterError
        from auvlab.fmu.parts import PARTS

        if args.model != "closed_loop":
            raise ParameterError("--part", args.part, "closed-loop for --model " + args.model)
        spec = PARTS[args.part](sc)
    try:
        path = build_fmu(spec, args.out, fmi_version=args.fmi)
    except FMUBuildError as exc:
        print(f"auvlab fmu build: {exc}")
        return 1
    print(f"wrote {path}")
    if args.validate:
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(path))
        for p in problems:
            print(f"  problem: {p}")
        if problems:
            return 1
        print("  fmpy.validate_fmu: no problems")
    return 0


def _cosim(args: argparse.Namespace) -> int:
    from auvlab.errors import ParameterError
    from auvlab.fmu.build import FMUBuildError, build_fmu
    from auvlab.fmu.closed_loop import closed_loop_spec
    from auvlab.fmu.cosim import cosim_case
    from auvlab.studies.experiments import PAPER_CASES

    cases = args.cases or list(PAPER_CASES)
    for c in cases:
        if c not in PAPER_CASES:
            raise ParameterError("--case", c, "one of " + ", ".join(PAPER_CASES))
    if args.parts:
        return _cosim_parts(args, args.cases or ["wave_mpc"])
    if args.steps is not None:
        raise ParameterError("--step", args.steps[0], "only with --parts")
    if args.duration is not None:
        raise ParameterError("--duration", args.duration, "only with --parts")
    try:
        fmu = build_fmu(closed_loop_spec(), args.out, fmi_version=args.fmi)
    except FMUBuildError as exc:
        print(f"auvlab fmu cosim: {exc}")
        return 1
    print(f"FMU: {fmu}")
    all_ok = True
    for case in cases:
        r = cosim_case(case, args.out, fmu_path=fmu)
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
    return 0 if all_ok else 1


def _cosim_parts(args: argparse.Namespace, cases: list[str]) -> int:
    from auvlab.fmu.build import FMUBuildError
    from auvlab.fmu.master import (
        SCHEMES,
        build_parts,
        check_options,
        coupling_errors,
        with_duration,
    )
    from auvlab.studies.experiments import paper_scenario

    steps = args.steps or [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0]
    schemes = list(SCHEMES) if args.scheme == "both" else [args.scheme]
    for case in cases:
        sc = paper_scenario(case)
        if args.duration is not None:
            sc = with_duration(sc, args.duration)
        for scheme in schemes:
            for h in steps:
                check_options(scheme, h, sc.run.guidance_period, sc.run.duration)
        try:
            fmus = build_parts(sc, args.out, fmi_version=args.fmi)
        except FMUBuildError as exc:
            print(f"auvlab fmu cosim: {exc}")
            return 1
        print(f"{case}: plant {fmus.plant}, controller {fmus.controller}, "
              f"monolithic {fmus.closed_loop}; {sc.run.duration:g} s")
        rows = coupling_errors(fmus, sc, steps, schemes)
        print(f"  {'scheme':13s} {'H (s)':>7s} {'pos vs FMU (m)':>15s} {'att vs FMU (rad)':>17s} "
              f"{'pos vs Python (m)':>18s} {'samples':>8s}  end")
        for r in rows:
            print(f"  {r.scheme:13s} {r.step:7.4g} {r.position_fmu:15.3e} {r.attitude_fmu:17.3e} "
                  f"{r.position_python:18.3e} {r.samples:8d}  {r.stop_reason}")
    return 0
