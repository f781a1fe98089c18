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
import os
import sys
from collections.abc import Sequence
from typing import TextIO

from auvlab import __version__
from auvlab.cli.common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USAGE,
    CLIError,
    OutputError,
    merge_verbosity,
    verbosity_parent,
)
from auvlab.errors import ParameterError

SUBCOMMANDS = ("reproduce", "follow", "plan", "fmu", "sweep")

#: Third-party loggers held at WARNING unless ``-v`` (INFO) or ``-vv`` (DEBUG).
THIRD_PARTY_LOGGERS = ("distributed", "dask", "tornado", "bokeh", "matplotlib", "PIL",
                       "cvxpy", "asyncio", "fsspec")

_DASK_LOG_ENV = "DASK_DISTRIBUTED__LOGGING__DISTRIBUTED"
#: Whether the user chose distributed's level (then the command line leaves it alone).
_DASK_LEVEL_FROM_USER = _DASK_LOG_ENV in os.environ

log = logging.getLogger("auvlab.cli")


def build_parser() -> argparse.ArgumentParser:
    parent = verbosity_parent()
    parser = argparse.ArgumentParser(
        prog="auvlab", parents=[verbosity_parent(top_level=True)],
        description="Plan a path for an underactuated AUV and follow it (IPSO-SP, LTV-MPC, "
                    "ADSMC). Results go to stdout, diagnostics to stderr; exit codes: 0 ok, "
                    "1 failed, 2 bad input, 3 diverged, 130 interrupted (docs/cli.md).",
    )
    parser.add_argument("--version", action="version", version=f"auvlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"auvlab.cli.{name}").add_parser(sub, [parent])
    return parser


class _StderrHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """Writes to whatever ``sys.stderr`` is at the time of each record (so a redirected
    or captured stderr gets the lines), marked so a second configure replaces it."""

    auvlab_cli = True

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property
    def stream(self) -> TextIO:
        return sys.stderr

    @stream.setter
    def stream(self, value: object) -> None:
        pass


class _Formatter(logging.Formatter):
    """``message`` for info, ``warning: message`` for warnings and errors; with ``-v``
    every line names its level and logger."""

    def __init__(self, detailed: bool) -> None:
        super().__init__("%(levelname)s %(name)s: %(message)s" if detailed else "%(message)s")
        self.detailed = detailed

    def format(self, record: logging.LogRecord) -> str:
        text = super().format(record)
        if not self.detailed and record.levelno >= logging.WARNING:
            text = f"{record.levelname.lower()}: {text}"
        return text


def configure_logging(verbosity: int) -> None:
    """Diagnostics to stderr: -1 = warnings only (``-q``), 0 = info, 1 = debug (``-v``),
    2 = debug for third-party libraries too (``-vv``)."""
    level = logging.WARNING if verbosity < 0 else logging.INFO if verbosity == 0 \
        else logging.DEBUG
    third = logging.WARNING if verbosity < 1 else logging.INFO if verbosity == 1 \
        else logging.DEBUG
    root = logging.getLogger()
    root.handlers[:] = [h for h in root.handlers if not getattr(h, "auvlab_cli", False)]
    handler = _StderrHandler()
    handler.setFormatter(_Formatter(detailed=verbosity > 0))
    root.addHandler(handler)
    root.setLevel(third)
    ours = logging.getLogger("auvlab")
    ours.handlers[:] = [h for h in ours.handlers if not getattr(h, "auvlab_cli", False)]
    ours.setLevel(level)
    ours.propagate = True
    for name in THIRD_PARTY_LOGGERS:
        logging.getLogger(name).setLevel(third)
    # distributed installs its own handler and levels when first imported, from its config
    # (read from the environment at import): give it the same level, unless the user set it.
    if not _DASK_LEVEL_FROM_USER:
        os.environ[_DASK_LOG_ENV] = logging.getLevelName(third).lower()


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = merge_verbosity(parser.parse_args(argv))
    except SystemExit as exc:  # argparse: usage errors (2, message on stderr), --help (0)
        return EXIT_OK if exc.code is None else exc.code if isinstance(exc.code, int) \
            else EXIT_USAGE
    configure_logging(args.verbosity)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except (ParameterError, CLIError) as exc:
        log.debug("refused", exc_info=True)
        print(f"auvlab: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OutputError as exc:
        log.debug("not written", exc_info=True)
        print(f"auvlab: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("auvlab: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
