"""Options shared by the subcommands: ``--engine`` and ``--no-figures``."""

from __future__ import annotations

import argparse
import sys

from auvlab.errors import ParameterError


def add_engine_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=("c", "python"), default=None,
                   help="closed-loop engine: c = the FMU's compiled C core (built on first "
                        "use and cached), python = the readable reference; default c where "
                        "it can be built, else python with a note on stderr")


def add_figures_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-figures", action="store_true",
                   help="do not draw or save any figure (results and tables only)")


def choose_engine(args: argparse.Namespace) -> str:
    """The engine the options ask for; the fallback note goes to stderr (one line).

    Raises:
        ParameterError: ``--engine c`` was asked for and the C engine is unavailable.
    """
    from auvlab.engine import EngineUnavailableError, select_engine

    try:
        engine, note = select_engine(getattr(args, "engine", None))
    except EngineUnavailableError as exc:
        raise ParameterError("--engine", "c", f"an engine that can be built here ({exc}); "
                             "use --engine python") from None
    if note:
        print(note, file=sys.stderr, flush=True)
    return engine
