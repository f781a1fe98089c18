"""The ``auvlab`` command line: one subcommand per part of the package.

Each subcommand lives in ``auvlab.cli.<name>`` and exposes ``add_parser(subparsers,
parents)``, which registers its options (``parents`` carries the shared ``-v`` / ``-q``)
and sets ``func`` (a callable taking the parsed namespace and returning an exit code).

Conventions, the same for every subcommand (see docs/cli.md):

* results (tables, the paths written) go to **stdout**; diagnostics (progress, notes,
  warnings, errors) go to **stderr** through :mod:`logging`;
* ``-v`` logs debug messages, ``-q`` only warnings and errors; both work before or after
  the subcommand;
* exit codes are the ``EXIT_*`` constants of :mod:`auvlab.cli.common`.

Library code never prints; these modules do.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from auvlab import __version__
from auvlab.cli.common import EXIT_INTERRUPTED, EXIT_USAGE, CLIError, verbosity_parent
from auvlab.errors import ParameterError

SUBCOMMANDS = ("reproduce", "follow", "plan", "fmu", "sweep")

log = logging.getLogger("auvlab.cli")


def build_parser() -> argparse.ArgumentParser:
    parent = verbosity_parent()
    parser = argparse.ArgumentParser(
        prog="auvlab", parents=[verbosity_parent(top_level=True)],
        description="Plan a path for an underactuated AUV and follow it (IPSO-SP, LTV-MPC, ADSMC).",
    )
    parser.add_argument("--version", action="version", version=f"auvlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"auvlab.cli.{name}").add_parser(sub, [parent])
    return parser


def configure_logging(verbosity: int) -> None:
    """Diagnostics to stderr: -1 = warnings only (``-q``), 0 = info, 1 = debug (``-v``)."""
    level = {-1: logging.WARNING, 0: logging.INFO}.get(verbosity, logging.DEBUG)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(
        "%(levelname)s %(name)s: %(message)s" if verbosity > 0 else "%(message)s"))
    root = logging.getLogger("auvlab")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False
    # Third-party chatter (distributed, matplotlib, cvxpy) only when asked for.
    logging.getLogger().setLevel(logging.DEBUG if verbosity > 0 else logging.WARNING)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    configure_logging(int(getattr(args, "verbosity", 0) or 0))
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except (ParameterError, CLIError) as exc:
        print(f"auvlab: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("auvlab: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
