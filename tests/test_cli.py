"""The command line's contract (docs/cli.md): every bad input of ``follow`` and ``plan``
ends with exit code 2 and a message naming the option or field, no traceback, before any
work; good inputs put results on stdout and diagnostics on stderr; ``-v`` / ``-q``; a
diverged run writes its files and exits 3."""

from __future__ import annotations

import errno
import functools
import json
import logging
import os
import shlex
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvlab import __version__
from auvlab.cli import THIRD_PARTY_LOGGERS, build_parser, configure_logging, main
from auvlab.cli.common import (
    EXIT_DIVERGED,
    EXIT_FAILED,
    EXIT_USAGE,
    CLIError,
    is_quiet,
    prepare_output_dir,
)

CORPUS = Path(__file__).parent / "corpus" / "cli"


def _corpus(name: str) -> list[tuple[list[str], list[str]]]:
    cases = []
    for line in (CORPUS / name).read_text(encoding="utf-8").splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        expected, argv = line.split(" | ", 1)
        cases.append((expected.split(","), shlex.split(argv)))
    return cases


BAD = _corpus("follow.txt") + _corpus("plan.txt")


@pytest.fixture(autouse=True)
def _restore_logging():
    """main() configures logging process-wide; give the next test what it had."""
    root, ours = logging.getLogger(), logging.getLogger("auvlab")
    saved = (root.handlers[:], root.level, ours.handlers[:], ours.level, ours.propagate,
             {n: logging.getLogger(n).level for n in THIRD_PARTY_LOGGERS},
             os.environ.get("DASK_DISTRIBUTED__LOGGING__DISTRIBUTED"))
    yield
    root.handlers[:], root.level = saved[0], saved[1]
    ours.handlers[:], ours.level, ours.propagate = saved[2], saved[3], saved[4]
    for name, level in saved[5].items():
        logging.getLogger(name).setLevel(level)
    if saved[6] is None:
        os.environ.pop("DASK_DISTRIBUTED__LOGGING__DISTRIBUTED", None)
    else:
        os.environ["DASK_DISTRIBUTED__LOGGING__DISTRIBUTED"] = saved[6]


def _expand(token: str, tmp: Path) -> str:
    """Replace the corpus placeholders (tests/corpus/cli/README.md) in one argv word."""
    if "{" not in token:
        return token
    for key in ("config:", "blocked:"):
        start = token.find("{" + key)
        if start >= 0:
            end = token.index("}", start)
            name = token[start + len(key) + 1:end]
            if key == "config:":
                value = str(CORPUS / "configs" / f"{name}.toml")
            else:
                folder = tmp / "blocked"
                (folder / name).mkdir(parents=True, exist_ok=True)
                value = str(folder)
            return token[:start] + value + token[end + 1:]
    simple = {"file": tmp / "a-file", "dir": tmp / "a-folder", "missing": tmp / "missing.toml",
              "fifo": tmp / "a-fifo", "latin1": tmp / "latin1.toml", "deep": tmp / "deep.toml",
              "tmp": tmp}
    (tmp / "a-file").write_text("x\n")
    (tmp / "a-folder").mkdir(exist_ok=True)
    if not (tmp / "a-fifo").exists():
        os.mkfifo(tmp / "a-fifo")
    (tmp / "latin1.toml").write_bytes(b'name = "caf\xe9"\n')
    (tmp / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    return token.format(**{k: str(v) for k, v in simple.items()})


def test_the_corpus_is_large_enough():
    assert len(BAD) >= 40
    assert {argv[0] for _, argv in BAD} == {"follow", "plan"}


@pytest.mark.parametrize("expected,argv", BAD, ids=[" ".join(a) for _, a in BAD])
def test_bad_input_is_refused_by_name(expected, argv, tmp_path, capsys):
    args = [_expand(a, tmp_path) for a in argv]
    never = tmp_path / "never"
    if "--out" not in args:
        args += ["--out", str(never)]
    code = main(args)
    out, err = capsys.readouterr()
    assert code == EXIT_USAGE, (args, out, err)
    for word in expected:
        assert word in err, (args, err)
    assert "Traceback" not in err + out
    assert ": error: " in err.rstrip().splitlines()[-1]  # ends with one clear line
    assert not never.exists()  # refused before any work


def test_an_unwritable_existing_folder_is_refused(capsys):
    if not Path("/proc/self").is_dir():
        pytest.skip("needs Linux /proc (a folder in which no file can be made, even as root)")
    assert main(["plan", "--runs", "1", "--out", "/proc"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "--out '/proc' cannot be written" in err and "Traceback" not in err


def test_prepare_output_dir_makes_the_folder_and_leaves_nothing(tmp_path):
    out = prepare_output_dir(tmp_path / "a" / "b", files=("x.json",))
    assert out.is_dir() and list(out.iterdir()) == []
    with pytest.raises(CLIError, match="--results is empty"):
        prepare_output_dir("", "--results")


@pytest.fixture()
def fast_plan(tmp_path):
    cfg = tmp_path / "fast.toml"
    cfg.write_text("generations = 5\nn_particles = 6\n")
    return cfg


def test_plan_results_on_stdout_diagnostics_on_stderr(tmp_path, fast_plan, capsys):
    out = tmp_path / "p"
    assert main(["plan", "--runs", "2", "--seed", "3", "--config", str(fast_plan),
                 "--no-figures", "--out", str(out)]) == 0
    stdout, stderr = capsys.readouterr()
    lines = stdout.splitlines()
    assert lines[0].startswith("run 1/2 seed 3: F = ")
    assert lines[1].startswith("run 2/2 seed 4: F = ")
    assert lines[2].startswith("fitness mean ")
    assert lines[3] == f"wrote {out / 'plan.json'}"
    assert len(lines) == 4
    assert "auvlab plan: IPSO, init lateral, 2 run(s)" in stderr
    assert "run 1/2" not in stderr and "wrote" not in stderr
    # the printed fitness is the one written
    data = json.loads((out / "plan.json").read_text())
    assert f"F = {data['runs'][0]['fitness']:.2f} " in lines[0]


def test_follow_results_on_stdout_diagnostics_on_stderr(tmp_path, capsys):
    out = tmp_path / "f"
    assert main(["follow", "--duration", "0.5", "--engine", "python", "--no-figures",
                 "--out", str(out)]) == 0
    stdout, stderr = capsys.readouterr()
    lines = stdout.splitlines()
    assert lines[0] == "stopped: duration at t = 0.5 s; QP failures: 0"
    assert [ln.split()[0] for ln in lines[1:8]] == [
        "convergence_time_y_e", "convergence_time_z_e", "rms_window_y_e", "rms_window_z_e",
        "ms_delta_s", "ms_delta_r", "propulsive_energy"]
    assert lines[8] == f"wrote {out}/trajectory.csv, metrics.json, scenario.toml"
    assert len(lines) == 9
    assert "auvlab follow: follow, mpc guidance, waves none, python engine" in stderr
    assert "\n  t =     0 s / 0 s\n" in stderr  # progress
    assert "  t = " not in stdout
    doc = json.loads((out / "metrics.json").read_text())
    metrics = doc["metrics"]
    # 0.5 s at T = 0.1 s: 5 guidance periods; the printed energy is the one written
    assert metrics["final_time"] == pytest.approx(0.5)
    # one unit per metric: the energy is the integral of X_tau u dt, in joules
    assert set(doc["units"]) == set(metrics)
    assert doc["units"]["propulsive_energy"] == "J" and doc["units"]["rms_y_e"] == "m"
    assert f"{metrics['propulsive_energy']:.6g}" == lines[7].split()[1]


def test_quiet_hides_progress_and_info_before_or_after_the_command(tmp_path, capsys):
    for argv in (["-q", "follow"], ["follow", "-q"]):
        assert main([*argv, "--duration", "0.3", "--engine", "python", "--no-figures",
                     "--out", str(tmp_path / "q")]) == 0
        stdout, stderr = capsys.readouterr()
        assert stderr == ""  # no INFO line (and nothing went wrong)
        assert stdout.startswith("stopped: duration")


def test_verbose_shows_debug_lines_before_or_after_the_command(tmp_path, capsys):
    for argv in (["-v", "follow"], ["follow", "-v"]):
        assert main([*argv, "--duration", "0.3", "--engine", "python", "--no-figures",
                     "--out", str(tmp_path / "v")]) == 0
        stdout, stderr = capsys.readouterr()
        assert "DEBUG auvlab.cli.follow: settings changed from the defaults: run.duration" \
            in stderr
        assert "INFO auvlab.cli.follow: auvlab follow:" in stderr
        assert "DEBUG" not in stdout


def test_verbosity_counts_add_up_on_both_sides():
    parser = build_parser()
    from auvlab.cli.common import merge_verbosity
    for argv, level in ((["follow"], 0), (["-v", "follow"], 1), (["follow", "-q"], -1),
                        (["-v", "follow", "-q"], 0), (["-v", "plan", "-v"], 2),
                        (["-q", "plan"], -1)):
        args = merge_verbosity(parser.parse_args(argv))
        assert args.verbosity == level, argv
        assert is_quiet(args) == (level < 0)


@pytest.mark.parametrize("verbosity,shown", [
    (-1, {"WARNING"}), (0, {"INFO", "WARNING"}), (1, {"DEBUG", "INFO", "WARNING"})])
def test_library_loggers_follow_the_verbosity(verbosity, shown, capsys):
    configure_logging(verbosity)
    for name in ("auvlab.model.loop", "auvlab.engine.core"):
        lg = logging.getLogger(name)
        lg.debug("probe DEBUG")
        lg.info("probe INFO")
        lg.warning("probe WARNING")
    err = capsys.readouterr().err
    for level in ("DEBUG", "INFO", "WARNING"):
        assert (err.count(f"probe {level}") == 2) == (level in shown), (verbosity, err)


@pytest.mark.parametrize("verbosity,shown", [(0, set()), (1, {"INFO"}), (2, {"DEBUG", "INFO"})])
def test_third_party_logs_are_quiet_unless_verbose(verbosity, shown, capsys):
    configure_logging(verbosity)
    for name in ("matplotlib.font_manager", "distributed.scheduler"):
        logging.getLogger(name).debug("chatter DEBUG")
        logging.getLogger(name).info("chatter INFO")
    err = capsys.readouterr().err
    for level in ("DEBUG", "INFO"):
        assert (f"chatter {level}" in err) == (level in shown)
    # distributed reads its level from the environment when it is first imported
    import auvlab.cli

    if not auvlab.cli._DASK_LEVEL_FROM_USER:
        expected = {0: "warning", 1: "info", 2: "debug"}[verbosity]
        assert os.environ["DASK_DISTRIBUTED__LOGGING__DISTRIBUTED"] == expected


def test_version_and_help_return_0(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"auvlab {__version__}"
    assert main(["follow", "--help"]) == 0
    assert "--wave-height" in capsys.readouterr().out
    assert main([]) == EXIT_USAGE


def _diverging(monkeypatch):
    """simulate() returns its run marked as diverged, as the loop does when the vehicle
    leaves the physical envelope."""
    import auvlab.engine

    real = auvlab.engine.simulate

    def simulate(*args, **kwargs):
        traj = real(*args, **kwargs)
        traj.meta["stop_reason"] = "diverged"
        traj.meta["divergence"] = "|y_e| > 1 km at t = 0.3 s (likely gains.k2)"
        return traj

    monkeypatch.setattr(auvlab.engine, "simulate", simulate)


def test_a_diverged_run_writes_its_files_and_exits_3(tmp_path, capsys, monkeypatch):
    _diverging(monkeypatch)
    out = tmp_path / "d"
    code = main(["follow", "--duration", "0.3", "--engine", "python", "--wave-height", "2",
                 "--no-figures", "--out", str(out)])
    assert code == EXIT_DIVERGED
    stdout, stderr = capsys.readouterr()
    assert stdout.startswith("stopped: diverged")
    assert {p.name for p in out.iterdir()} == {"trajectory.csv", "metrics.json",
                                               "scenario.toml"}
    [line] = [ln for ln in stderr.splitlines() if "the run diverged" in ln]
    assert "likely gains.k2" in line
    assert "waves.height" in line and "run.duration" in line  # what the user changed


def test_a_run_whose_arithmetic_fails_exits_3_naming_the_settings(tmp_path, capsys,
                                                                   monkeypatch):
    import auvlab.engine

    def simulate(*args, **kwargs):
        raise OverflowError("math range error")

    monkeypatch.setattr(auvlab.engine, "simulate", simulate)
    code = main(["follow", "--hydro-scale", "2", "--engine", "python", "--out",
                 str(tmp_path / "o")])
    assert code == EXIT_DIVERGED
    err = capsys.readouterr().err
    assert "OverflowError" in err and "plant.hydro_scale" in err and "Traceback" not in err
    assert list((tmp_path / "o").iterdir()) == []


def test_console_entry_point_exit_code(tmp_path):
    """The installed script returns main()'s code to the shell."""
    import subprocess

    proc = subprocess.run([sys.executable, "-c", "import sys; from auvlab.cli import main; "
                           "sys.exit(main(sys.argv[1:]))", "plan", "--runs", "0", "--out",
                           str(tmp_path / "x")], capture_output=True, text=True, timeout=60)
    assert proc.returncode == EXIT_USAGE
    assert proc.stdout == "" and "--runs" in proc.stderr


@functools.cache
def _parser():
    return build_parser()


FLOAT_OPTIONS = ("--wave-height", "--wave-period", "--wave-direction", "--lookahead",
                 "--boundary-layer", "--hydro-scale", "--duration")


@settings(max_examples=150, deadline=None)
@given(option=st.sampled_from(FLOAT_OPTIONS),
       value=st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
           [0.0, -0.0, 1e-320, 1e308, -1e308, 0.5, 20.0, 60.0, 1e5, 1e5 + 1]))
def test_any_float_option_gives_a_scenario_or_an_error_naming_it(option, value):
    """Property: every number given to a float option of ``follow`` either becomes a
    valid Scenario or is refused by a CLIError naming that option (never anything else)."""
    from auvlab.cli.follow import scenario_from_args

    args = _parser().parse_args(["follow", f"{option}={value!r}"])
    try:
        sc = scenario_from_args(args)
    except CLIError as exc:
        assert str(exc).startswith(f"{option} = "), exc
    else:
        assert sc.run.duration > 0 and 0 <= sc.waves.height <= 20


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(min_value=-(2**70), max_value=2**70))
def test_any_wave_seed_gives_a_scenario_or_an_error_naming_it(seed):
    from auvlab.cli.follow import scenario_from_args

    args = _parser().parse_args(["follow", "--waves", "irregular", f"--wave-seed={seed}"])
    try:
        sc = scenario_from_args(args)
    except CLIError as exc:
        assert str(exc).startswith("--wave-seed = "), exc
    else:
        assert sc.waves.seed == seed


def _disk_full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device", "metrics.json")


def test_a_full_disk_while_writing_is_an_error_naming_the_folder(tmp_path, capsys,
                                                                 monkeypatch):
    import auvlab.cli.plan
    import auvlab.results.io

    monkeypatch.setattr(auvlab.results.io, "write_json", _disk_full)  # follow's writer
    monkeypatch.setattr(auvlab.cli.plan, "write_json", _disk_full)
    for argv in (["follow", "--duration", "0.2", "--engine", "python", "--no-figures"],
                 ["plan", "--runs", "1", "--no-figures", "--config",
                  str(CORPUS / "configs" / "plan_fast.toml")]):
        out = tmp_path / argv[0]
        assert main([*argv, "--out", str(out)]) == EXIT_FAILED
        err = capsys.readouterr().err
        assert f"--out {str(out)!r}: the results could not be written: No space left" in err
        assert "Traceback" not in err


def test_a_real_diverged_run_writes_its_files_and_exits_3(tmp_path, capsys):
    """Valid settings that blow up (every gain at 1000): files written, exit 3, one line
    naming the settings."""
    out = tmp_path / "div"
    code = main(["follow", "--config", str(CORPUS / "configs" / "diverging_gains.toml"),
                 "--engine", "python", "--duration", "5", "--out", str(out)])
    stdout, stderr = capsys.readouterr()
    assert (out / "metrics.json").exists(), stderr  # the loop stopped the run
    meta = json.loads((out / "metrics.json").read_text())["meta"]
    assert meta["stop_reason"] == "diverged", meta
    assert code == EXIT_DIVERGED
    assert {"trajectory.csv", "metrics.json", "scenario.toml"} <= {
        p.name for p in out.iterdir()}
    assert stdout.startswith("stopped: diverged")
    [line] = [ln for ln in stderr.splitlines() if "the run diverged" in ln]
    assert "gains.k" in line and "Traceback" not in stderr


# ---------------------------------------------------------------- the engine used
@pytest.mark.parametrize("available", [True, False])
def test_follow_records_the_engine_that_ran_after_any_fallback(available, tmp_path, capsys,
                                                               monkeypatch):
    """Without --engine, follow uses c where it builds, else python with a note: the one
    that actually ran is in metrics.json (top level and meta) and scenario.toml."""
    import auvlab.engine

    ran: list[str] = []
    real = auvlab.engine.simulate

    def simulate(*args, engine, **kwargs):
        ran.append(engine)
        return real(*args, engine="python", **kwargs)  # same numbers, whichever asked

    def select_engine(requested=None):
        return ("c", None) if available else (
            "python", "auvlab: using the python engine: no C compiler (test)")

    monkeypatch.setattr(auvlab.engine, "simulate", simulate)
    monkeypatch.setattr(auvlab.engine, "select_engine", select_engine)
    out = tmp_path / "f"
    assert main(["follow", "--duration", "0.3", "--no-figures", "--out", str(out)]) == 0
    expected = "c" if available else "python"
    assert ran == [expected]
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["engine"] == expected and doc["meta"]["engine"] == expected
    first = (out / "scenario.toml").read_text().splitlines()[0]
    assert first == f"# run by auvlab follow on the {expected} engine (--engine {expected})"
    assert ("no C compiler (test)" in capsys.readouterr().err) == (not available)


def test_the_scenario_written_by_follow_reads_back(tmp_path):
    from auvlab.settings.scenario import load_scenario

    out = tmp_path / "f"
    assert main(["follow", "--duration", "0.3", "--engine", "python", "--wave-height", "0.5",
                 "--no-figures", "--out", str(out)]) == 0
    sc = load_scenario(out / "scenario.toml")  # the engine line is a comment
    assert sc.waves.height == 0.5 and sc.run.duration == 0.3


# ---------------------------------------------------------------- stale figures
def _earlier_figure(out: Path, name: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    (out / name).write_bytes(b"\x89PNG of an earlier run")
    (out / "other.png").write_bytes(b"\x89PNG not ours")
    return out / name


def test_follow_no_figures_removes_an_earlier_figure(tmp_path, capsys):
    out = tmp_path / "f"
    stale = _earlier_figure(out, "follow.png")
    assert main(["follow", "--duration", "0.3", "--engine", "python", "--no-figures",
                 "--out", str(out)]) == 0
    assert not stale.exists() and (out / "other.png").exists()
    stdout, stderr = capsys.readouterr()
    [line] = [ln for ln in stderr.splitlines() if "follow.png" in ln]
    assert line == (f"--no-figures: removed follow.png of an earlier run from {out}, which "
                    "would not match the new results")
    assert stdout.splitlines()[-1] == f"wrote {out}/trajectory.csv, metrics.json, scenario.toml"


def test_follow_without_a_figure_to_draw_removes_an_earlier_one(tmp_path, capsys,
                                                                monkeypatch):
    """A run that stops after its first sample has no figure: the earlier one goes, in
    the one warning line that says why."""
    import auvlab.engine
    from auvlab.results.trajectory import Trajectory

    real = auvlab.engine.simulate

    def one_sample(*args, **kwargs):
        tr = real(*args, **kwargs)
        return Trajectory({k: v[:1] for k, v in tr.signals.items()}, tr.meta)

    monkeypatch.setattr(auvlab.engine, "simulate", one_sample)
    out = tmp_path / "f"
    stale = _earlier_figure(out, "follow.png")
    assert main(["follow", "--duration", "0.3", "--engine", "python", "--out", str(out)]) == 0
    assert not stale.exists() and (out / "other.png").exists()
    err = capsys.readouterr().err
    [line] = [ln for ln in err.splitlines() if "no figure" in ln]
    assert "the run stopped after its first sample: removed follow.png" in line
    assert line.startswith("warning: ")


def test_plan_no_figures_removes_an_earlier_figure(tmp_path, fast_plan, capsys):
    out = tmp_path / "p"
    stale = _earlier_figure(out, "plan.png")
    assert main(["plan", "--runs", "1", "--config", str(fast_plan), "--no-figures",
                 "--out", str(out)]) == 0
    assert not stale.exists() and (out / "other.png").exists()
    stdout, stderr = capsys.readouterr()
    assert "--no-figures: removed plan.png of an earlier run" in stderr
    assert "removed" not in stdout
    # -q: the results only, nothing on stderr
    _earlier_figure(out, "plan.png")
    assert main(["plan", "-q", "--runs", "1", "--config", str(fast_plan), "--no-figures",
                 "--out", str(out)]) == 0
    assert not stale.exists() and capsys.readouterr().err == ""
