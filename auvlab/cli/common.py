"""What every subcommand shares: verbosity, exit codes, output folders, input files,
errors that name the option, ``--engine`` and ``--no-figures``."""

from __future__ import annotations

import argparse
import logging
import os
import stat
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

from auvlab.errors import ParameterError
from auvlab.settings.budgets import MAX_TOML_BYTES

log = logging.getLogger("auvlab.cli")

#: Exit codes of every subcommand (documented in docs/cli.md).
EXIT_OK = 0
#: The run finished but what it was asked to show did not hold (a claim not reproduced
#: with ``reproduce --strict``, a co-simulation outside its tolerance, failed sweep cases),
#: or its results could not be written.
EXIT_FAILED = 1
#: Bad input: an option, a settings file or a value out of range; nothing was run.
EXIT_USAGE = 2
#: A run left the physical envelope (``stop_reason == "diverged"``); results were written.
EXIT_DIVERGED = 3
#: Interrupted by the user (Ctrl-C, SIGINT); finished work is kept.
EXIT_INTERRUPTED = 130
#: Stopped by SIGTERM (128 + 15, the shell's convention); finished work is kept.
EXIT_TERMINATED = 143

#: Largest settings file read (bytes): the settings reader's own bound
#: (``auvlab.settings.budgets``), checked before the file is opened, so a wrong path (a
#: log, a device) is refused with the option's name and never read whole into memory.
MAX_CONFIG_BYTES = MAX_TOML_BYTES

# Where ``-v`` / ``-q`` given after the subcommand are counted (argparse parses the
# subcommand's options into a namespace of its own and would overwrite the top level's
# count; ``verbosity()`` adds the two).
_SUB_DEST = "verbosity_after_command"


class CLIError(Exception):
    """An input the command line refuses with exit code 2; the message names the option."""


class OutputError(Exception):
    """The work was done but its results could not be written (a full disk, a folder
    removed meanwhile): exit code 1 (``EXIT_FAILED``), the message names the folder."""


@contextmanager
def writing_results(out: Path, option: str = "--out") -> Iterator[None]:
    """Turn an OSError while writing the results into ``out`` into an OutputError."""
    try:
        yield
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        raise OutputError(f"{option} {str(out)!r}: the results could not be written: "
                          f"{exc.strerror or exc}{where}") from None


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
    dest = "verbosity" if top_level else _SUB_DEST
    default = 0 if top_level else argparse.SUPPRESS
    p.add_argument("-v", "--verbose", dest=dest, action=_count(+1), default=default,
                   help="log debug messages on stderr (-vv: third-party debug too)")
    p.add_argument("-q", "--quiet", dest=dest, action=_count(-1), default=default,
                   help="log only warnings and errors (no progress lines)")
    return p


def verbosity(args: argparse.Namespace) -> int:
    """-1 or less = quiet, 0 = normal, 1 = debug, 2 = debug for third-party libraries too."""
    return int(getattr(args, "verbosity", 0) or 0) + int(getattr(args, _SUB_DEST, 0) or 0)


def merge_verbosity(args: argparse.Namespace) -> argparse.Namespace:
    """Store the total count of ``-v`` / ``-q`` (both sides of the subcommand) in
    ``args.verbosity``."""
    total = verbosity(args)
    args.verbosity = total
    setattr(args, _SUB_DEST, 0)
    return args


def is_quiet(args: argparse.Namespace) -> bool:
    return verbosity(args) < 0


def path_option(text: str) -> Path:
    """argparse ``type`` of a path option: an empty string is an error (``Path("")`` would
    silently mean the current folder)."""
    if not text:
        raise argparse.ArgumentTypeError("an empty path; give a file or folder name")
    return Path(text)


def prepare_output_dir(path: str | Path, option: str = "--out", *,
                       files: Sequence[str] = ()) -> Path:
    """Check, before any work, that ``path`` is (or can become) a writable folder.

    Creates the folder if needed and proves it writable with a temporary file. ``files``
    are the names the command will write there: none may be an existing folder.

    Raises:
        CLIError: naming ``option``, when the path is empty, a file, a device or not
            writable, or one of ``files`` is in the way.
    """
    if str(path) == "":
        raise CLIError(f"{option} is empty; give a folder to write the results into")
    out = Path(path)
    try:
        if out.exists() and not out.is_dir():
            raise CLIError(f"{option} {str(out)!r} is not a folder (it is a file or a "
                           "device); give a folder to write the results into")
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".auvlab-write-test-", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise CLIError(f"{option} {str(out)!r} cannot be written: {exc.strerror or exc}") \
            from None
    except ValueError as exc:  # e.g. an embedded NUL byte
        raise CLIError(f"{option} {str(out)!r} is not a usable path ({exc})") from None
    for name in files:
        if (out / name).is_dir():
            raise CLIError(f"{option} {str(out)!r}: {name!r} there is a folder; the "
                           "command writes a file of that name")
    return out


def check_input_file(path: str | Path, option: str = "--config",
                     max_bytes: int = MAX_CONFIG_BYTES) -> Path:
    """``path`` names a readable regular file of at most ``max_bytes``.

    Raises:
        CLIError: naming ``option``, for a missing file, a folder, a device or a pipe, a
            file too large or one that cannot be opened.
    """
    if str(path) == "":
        raise CLIError(f"{option} is empty; give the path of a TOML file")
    p = Path(path)
    try:
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise CLIError(f"{option} {str(p)!r} is {kind}; give the path of a TOML file")
        if st.st_size > max_bytes:
            raise CLIError(f"{option} {str(p)!r} is {st.st_size} bytes; a settings file "
                           f"is at most {max_bytes} bytes")
        with open(p, "rb"):
            pass
    except OSError as exc:
        raise CLIError(f"{option} {str(p)!r} cannot be read: {exc.strerror or exc}") \
            from None
    except ValueError as exc:
        raise CLIError(f"{option} {str(p)!r} is not a usable path ({exc})") from None
    return p


@contextmanager
def reading_settings(path: str | Path, option: str = "--config") -> Iterator[None]:
    """Turn whatever reading and validating the settings file ``path`` raises into a
    CLIError naming ``option`` (and the field, when the reader names one).

    Only wraps the reading of settings: no run has started, so any exception there
    (including a TypeError or RecursionError from a file of an unexpected shape) is an
    input the user can fix; ``-v`` logs its traceback.
    """
    where = f"{option} {str(path)!r}"
    try:
        yield
    except CLIError:
        raise
    except ParameterError as exc:
        if exc.field == option:  # the reader already names the option
            raise
        raise CLIError(f"{where}: {exc}") from None
    except UnicodeDecodeError as exc:
        raise CLIError(f"{where} is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at "
                       f"offset {exc.start}); save it as UTF-8") from None
    except OSError as exc:
        raise CLIError(f"{where} cannot be read: {exc.strerror or exc}") from None
    except RecursionError:
        raise CLIError(f"{where} is nested too deeply to be a settings file") from None
    except (TypeError, ValueError, KeyError, IndexError, AttributeError,
            ArithmeticError) as exc:
        log.debug("reading %s", where, exc_info=True)
        raise CLIError(f"{where} has a value of the wrong shape ({type(exc).__name__}: "
                       f"{exc})") from None


@contextmanager
def naming_options(options: Mapping[str, str], values: Mapping[str, object],
                   notes: Mapping[str, str] | None = None) -> Iterator[None]:
    """Turn a ParameterError about a settings field set by an option into a CLIError
    naming the option. ``options`` maps field names (``"waves.height"``) to options
    (``"--wave-height"``); ``values`` maps options to what the user gave; ``notes`` adds
    a remark per option (say, when the option's unit is not the field's)."""
    try:
        yield
    except ParameterError as exc:
        option = options.get(exc.field)  # errors name the field's full TOML path
        if option is None:
            raise
        value = values.get(option, exc.value)
        note = (notes or {}).get(option)
        raise CLIError(f"{option} = {value!r} is not allowed ({exc.field}); expected "
                       f"{exc.allowed}" + (f" ({note})" if note else "")) from None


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
    log.debug("engine: %s", engine)
    return engine


def discard_stale_figures(out: Path, names: Sequence[str], why: str,
                          logger: logging.Logger = log, level: int = logging.INFO,
                          ) -> list[str]:
    """Delete the figures ``names`` that an earlier run left in ``out`` and that this run
    did not draw (``why``), so that no figure in the folder disagrees with its tables; one
    stderr line (at ``level``) says so. Returns the names deleted."""
    from auvlab.results.io import remove_stale

    removed = remove_stale(out, names)
    if removed:
        logger.log(level, "%s", stale_note(why, removed, out))
    return removed


def stale_note(why: str, removed: Sequence[str], out: Path) -> str:
    """The one stderr line of every command that deleted outputs of an earlier run."""
    return (f"{why}: removed {', '.join(removed)} of an earlier run from {out}, which would "
            "not match the new results")

