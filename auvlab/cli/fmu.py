"""``auvlab fmu``: build the closed-loop FMU (``build``) and co-simulate it against the
Python reference (``cosim``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from auvlab.fmu.models import MODELS


def _default_model() -> str:
    return "closed_loop" if "closed_loop" in MODELS else "oscillator"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``fmu`` with its sub-subcommands on the dispatcher's ``subparsers``."""
    parser = subparsers.add_parser(
        "fmu", help="build / co-simulate the FMI 2.0 co-simulation FMU (C, libc + libm)",
        description="Build the closed loop as an FMI 2.0 co-simulation FMU with the system "
                    "C compiler, or co-simulate it with fmpy against the Python reference.")
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])
    sub = parser.add_subparsers(dest="fmu_command", metavar="ACTION")

    build = sub.add_parser("build", help="compile and zip <modelIdentifier>.fmu")
    build.add_argument("--out", type=Path, default=Path("."),
                       help="folder to write the .fmu into (default: current folder)")
    build.add_argument("--model", choices=sorted(MODELS), default=_default_model(),
                       help="which model to export (default: %(default)s)")
    build.add_argument("--validate", action="store_true",
                       help="also run fmpy's validate_fmu on the result")
    build.set_defaults(func=_build)


def _build(args: argparse.Namespace) -> int:
    from auvlab.fmu.build import FMUBuildError, build_fmu

    spec = MODELS[args.model]()
    try:
        path = build_fmu(spec, args.out)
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
