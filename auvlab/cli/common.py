"""What every subcommand shares: verbosity, exit codes, output folders, ``--engine`` and
``--no-figures``."""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
from pathlib import Path

from auvlab.errors import ParameterError

log = logging.getLogger("auvlab.cli")

#: Exit codes of every subcommand (documented in docs/cli.md).
EXIT_OK = 0
#: The run finished but what it was asked to show did not hold (a claim not reproduced,
#: a co-simulation outside its tolerance, failed sweep cases).
EXIT_FAILED = 1
#: Bad input: an option, a settings file or a value out of range; nothing was run.
EXIT_USAGE = 2
#: A run left the physical envelope (``stop_reason == "diverged"``); results were written.
EXIT_DIVERGED = 3
#: Interrupted by the user (Ctrl-C); finished work is kept.
EXIT_INTERRUPTED = 130


class CLIError(Exception):
    """An input the command line refuses with exit code 2; the message names the option."""


def _count(delta: int) -> type[argparse.Action]:
    class Count(argparse.Action):
        def __init__(self, option_strings: list[str], dest: str, **kwargs: object) -> None:
            super().__init__(option_strings, dest, nargs=0, **kwargs)  # type: ignore[arg-type]

        def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                     values: object, option_string: str | None = None) -> None:
            setattr(namespace, self.dest, (getattr(namespace, self.dest, 0) or 0) + delta)
    return Count


def verbosity_parent(top_level: bool = False) -> argparse.ArgumentParser:
    """``-v`` / ``-q``, accepted before and after the subcommand (they add up)."""
    p = argparse.ArgumentParser(add_help=False)
    default = 0 if top_level else argparse.SUPPRESS
    p.add_argument("-v", "--verbose", dest="verbosity", action=_count(+1), default=default,
                   help="log debug messages on stderr")
    p.add_argument("-q", "--quiet", dest="verbosity", action=_count(-1), default=default,
                   help="log only warnings and errors (no progress lines)")
    return p


def is_quiet(args: argparse.Namespace) -> bool:
    return int(getattr(args, "verbosity", 0) or 0) < 0


def prepare_output_dir(path: str | Path, option: str = "--out") -> Path:
    """Check, before any work, that ``path`` is (or can become) a writable folder.

    Creates the folder if needed and proves it writable with a temporary file.

    Raises:
        CLIError: naming ``option``, when the path is a file, a device or not writable.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise CLIError(f"{option} {str(out)!r} is not a folder (it is a file or a device); "
                       "give a folder to write the results into")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".auvlab-write-test-", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise CLIError(f"{option} {str(out)!r} cannot be written: {exc.strerror or exc}") \
            from None
    return out


def add_engine_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=("c", "python"), default=None,
                   help="closed-loop engine: c = the FMU's compiled C core (built on first "
                        "use and cached), python = the readable reference; default c where "
                        "it can be built, else python with a note on stderr")


def add_figures_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-figures", action="store_true",
                   help="do not draw or save any figure (results and tables only)")


def choose_engine(args: argparse.Namespace) -> str:
    """The engine the options ask for; the fallback note goes to the log (stderr).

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
        log.warning("%s", note)
    return engine
