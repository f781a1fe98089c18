"""Fault injection for ``auvlab sweep``: kills, concurrent sweeps and a full disk.

    python benchmarks/fault_injection.py --rounds 10            # the long form, a table
    python benchmarks/fault_injection.py --rounds 2 --modes pool

A small sweep is first run serially and uninterrupted (the reference). Then, in each
*mode* (``serial``, ``pool``: a 2-process pool, ``dask``: a 2-worker LocalCluster), the
same sweep is run into a fresh folder ``--rounds`` times, sending each time a random
signal (SIGINT, SIGTERM or SIGKILL) at a random moment while cases run, and resumed until
it completes. Checked:

* after every kill: every row in the table is a row of the reference (none changed), no
  case id twice; no process the sweep started is alive 5 s after its end (orphans), and
  the sweep's stdout/stderr pipes close (``auvlab sweep | cat`` ends);
* at the end: ``sweep.csv`` is byte-identical to the reference (no row lost, duplicated
  or changed); no temporary file (``*.tmp``) and no lock file is left.

Then: two sweeps started into one folder (the second must be refused with exit 2 naming
the holder's pid, the first must complete with the reference table), and a sweep into a
64 KiB tmpfs (mounted if the machine allows it, else skipped: the in-process simulated
ENOSPC is in tests/test_sweep_faults.py), which must end with exit 1 and a message naming
the folder, no traceback, and resume to the reference once there is room.

The cases are a stand-in (``slow_case``: a fixed sleep and deterministic outputs from the
case's scenario), so a kill lands at a controlled moment and the script runs in seconds;
``--real`` runs the closed loop instead (Python engine, short runs). The short form runs
in CI as tests/test_sweep_faults.py.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

SPEC_TOML = """\
[sweep]
design = "random"
samples = {samples}
seed = 5

[waves]
height = {{ min = 0.5, max = 1.5 }}
period = {{ min = 4.0, max = 8.0 }}

[run]
duration = 6.0

[metrics]
window = [2.0, 6.0]

[[guidance]]
law = "mpc"

[[guidance]]
law = "los"
lookahead = 5.0
"""

#: Seconds one stand-in case takes.
DELAY = 0.08
MODES: dict[str, list[str]] = {
    "serial": ["--workers", "1"],
    "pool": ["--workers", "2"],
    "dask": ["--dask", "--workers", "2"],
}
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)


def slow_case(case: Any) -> dict[str, Any]:
    """The stand-in evaluator: sleeps ``DELAY`` s (``AUVLAB_FAULT_DELAY`` if set), returns
    values fixed by the case."""
    time.sleep(float(os.environ.get("AUVLAB_FAULT_DELAY", DELAY)))
    w = case.scenario.waves
    factor = 1.0 if case.law == "mpc" else 2.0
    return {"stop_reason": "duration", "ms_delta_r": factor * w.height * w.period,
            "rms_window_y_e": w.height / factor, "note": f"h={w.height!r}"}


def child(argv: list[str]) -> int:
    """``auvlab`` with the stand-in evaluator (unless ``AUVLAB_FAULT_REAL`` is set)."""
    from auvlab.cli import main

    if not os.environ.get("AUVLAB_FAULT_REAL"):
        import auvlab.studies.sweep.worker as worker

        worker.make_evaluator = lambda engine="python": slow_case  # type: ignore[assignment]
    return main(argv)


# ------------------------------------------------------------------ processes
def _stat(pid: int) -> tuple[str, int] | None:
    """(state, ppid) of a process, None if gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    return fields[0], int(fields[1])


def descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (Linux /proc)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            st = _stat(int(entry.name))
            if st is not None:
                parents[int(entry.name)] = st[1]
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    st = _stat(pid)
    return st is not None and st[0] not in ("Z", "X")


def sweep_command(out: Path, config: Path, mode: str) -> list[str]:
    return [sys.executable, str(Path(__file__).resolve()), "child", "sweep", "--config",
            str(config), "--out", str(out), "--no-report", "--engine", "python", "-q",
            *MODES[mode]]


def child_env(real: bool) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("AUVLAB_FAULT_REAL", None)
    if real:
        env["AUVLAB_FAULT_REAL"] = "1"
    env["PYTHONUNBUFFERED"] = "1"
    return env


@dataclass
class Kill:
    """One interrupted run."""

    mode: str
    signal: str
    after: float  # s after the sweep took its lock
    rc: int | None
    rows_before: int
    rows_after: int
    orphans: list[int] = field(default_factory=list)
    pipes_closed: bool = True
    traceback: bool = False
    problems: list[str] = field(default_factory=list)
    stderr: str = ""


def data_rows(path: Path) -> list[dict[str, str]]:
    from auvlab.studies.sweep.engine import read_table

    return read_table(path) if path.is_file() else []


def _wait_for(predicate: Any, timeout: float, period: float = 0.02) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(period)
    return bool(predicate())


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def kill_once(cmd: list[str], out: Path, mode: str, sig: signal.Signals, delay: float,
              reference: dict[str, dict[str, str]], env: dict[str, str],
              anchor: str = "lock") -> Kill:
    """Start the sweep, send ``sig`` ``delay`` s after it holds its lock (``anchor =
    "lock"``) or after its first new row (``"row"``), check the aftermath."""
    before = len(data_rows(out / "sweep.csv"))
    lock = out / ".sweep.lock"
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    started = _wait_for(lambda: lock.is_file() and proc.poll() is None and
                        str(proc.pid) in lock.read_text(), 60.0)
    if started and anchor == "row":
        size = _size(out / "sweep.csv")  # the table as rewritten at the start
        _wait_for(lambda: lock.is_file() and _size(out / "sweep.csv") > size
                  or proc.poll() is not None, 60.0)
    time.sleep(delay if started else 0.0)
    family = descendants(proc.pid)
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=60.0)
        pipes = True
    except subprocess.TimeoutExpired:  # something still holds the pipes
        pipes = False
        proc.kill()
        _, err = proc.communicate()
    orphans = [p for p in family if not _wait_for(lambda p=p: not alive(p), 5.0)]
    for p in orphans:  # leave the machine clean for the next round
        with contextlib.suppress(OSError):
            os.kill(p, signal.SIGKILL)
    rows = data_rows(out / "sweep.csv")
    problems = []
    ids = [r["case_id"] for r in rows]
    if len(ids) != len(set(ids)):
        problems.append("a case id twice")
    changed = [r["case_id"] for r in rows if reference.get(r["case_id"]) != r]
    if changed:
        problems.append(f"{len(changed)} row(s) differ from the reference")
    expected = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -9}[sig]
    allowed = {expected, 0}  # 0: it finished before the signal
    if len(rows) == len(reference):  # done: the signal came after the handlers were gone
        allowed.add(-int(sig))
    if proc.returncode not in allowed:
        problems.append(f"exit code {proc.returncode}, expected {expected}")
    text = err.decode(errors="replace")
    return Kill(mode, sig.name, delay, proc.returncode, before, len(rows), orphans, pipes,
                "Traceback" in text, problems, text)


def litter(out: Path) -> list[str]:
    return sorted(str(p.relative_to(out)) for p in out.rglob("*")
                  if p.name.endswith(".tmp") or p.name == ".sweep.lock"
                  or p.name.startswith(".auvlab-write-test-"))


@dataclass
class Campaign:
    mode: str
    kills: list[Kill]
    identical: bool
    litter: list[str]
    resumes: int

    @property
    def ok(self) -> bool:
        return self.identical and not self.litter and all(
            not k.problems and not k.orphans and k.pipes_closed and not k.traceback
            for k in self.kills)


def reference_run(work: Path, config: Path, env: dict[str, str]) -> Path:
    """The uninterrupted serial run; returns its table's path."""
    ref = work / "reference"
    done = subprocess.run(sweep_command(ref, config, "serial"), capture_output=True,
                          env=env, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f"reference run failed: {done.stderr.decode()[-2000:]}")
    return ref / "sweep.csv"


def campaign(work: Path, config: Path, mode: str, rounds: int, rng: random.Random,
             reference_csv: Path, env: dict[str, str], max_delay: float = 1.0) -> Campaign:
    """``rounds`` kills of a sweep in ``mode``, then resumes until it completes."""
    from auvlab.studies.sweep.table import read_rows

    reference_bytes = reference_csv.read_bytes()
    reference = {r["case_id"]: r for r in read_rows(reference_csv)}
    out = work / f"faulted-{mode}"
    cmd = sweep_command(out, config, mode)
    kills = [kill_once(cmd, out, mode, rng.choice(SIGNALS), rng.uniform(0.0, max_delay),
                       reference, env, "row" if rng.random() < 0.7 else "lock")
             for _ in range(rounds)]
    resumes = 0
    while True:  # resume until complete
        resumes += 1
        done = subprocess.run(cmd, capture_output=True, env=env, timeout=600)
        if done.returncode == 0 or resumes > 3:
            break
    identical = (out / "sweep.csv").read_bytes() == reference_bytes
    return Campaign(mode, kills, identical, litter(out), resumes)


def concurrent(work: Path, config: Path, reference_bytes: bytes,
               env: dict[str, str]) -> list[str]:
    """Two sweeps into one folder: the second refused (exit 2, the holder's pid named),
    the first intact. Returns the problems found."""
    out = work / "concurrent"
    cmd = sweep_command(out, config, "pool")
    # the first sweep's cases are slow enough that it still holds the lock however long
    # the second takes to start on a loaded machine (same outputs, so the same table)
    slow = {**env, "AUVLAB_FAULT_DELAY": "0.5"}
    first = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=slow)
    _wait_for(lambda: (out / ".sweep.lock").is_file(), 60.0)
    second = subprocess.run(cmd, capture_output=True, env=env, timeout=600)
    _, first_err = first.communicate(timeout=600)
    problems = []
    err = second.stderr.decode(errors="replace")
    if second.returncode != 2:
        problems.append(f"second sweep exit code {second.returncode}, expected 2")
    if f"pid {first.pid}" not in err or str(out) not in err:
        problems.append(f"second sweep's message does not name the folder and pid: {err!r}")
    if "Traceback" in err:
        problems.append("traceback")
    if first.returncode != 0:
        problems.append(f"first sweep exit code {first.returncode}: "
                        f"{first_err.decode(errors='replace')[-2000:]!r}")
    if (out / "sweep.csv").read_bytes() != reference_bytes:
        problems.append("first sweep's table differs from the reference")
    if litter(out):
        problems.append(f"litter {litter(out)}")
    return problems


@contextlib.contextmanager
def small_tmpfs(size: str = "64k") -> Iterator[Path | None]:
    """A fresh tmpfs of ``size`` (None when mounting is not allowed here)."""
    where = Path(tempfile.mkdtemp(prefix="auvlab-full-"))
    try:
        mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs",
                                  str(where)], capture_output=True).returncode == 0 \
            if sys.platform.startswith("linux") else False
    except OSError:
        mounted = False
    try:
        yield where if mounted else None
    finally:
        if mounted:
            subprocess.run(["umount", "-l", str(where)], capture_output=True)
        with contextlib.suppress(OSError):
            where.rmdir()


def full_disk(work: Path, env: dict[str, str]) -> list[str] | None:
    """A sweep whose table cannot fit: exit 1 naming the folder, no traceback; then a
    resume with room gives the reference. None when no tmpfs can be mounted."""
    config = work / "big.toml"
    config.write_text(SPEC_TOML.format(samples=150))
    fast = dict(env, AUVLAB_FAULT_DELAY="0")
    with small_tmpfs() as mount:
        if mount is None:
            return None
        out = mount / "sweep"
        done = subprocess.run(sweep_command(out, config, "serial"), capture_output=True,
                              env=fast, timeout=600)
        err = done.stderr.decode(errors="replace")
        problems = []
        if done.returncode != 1:
            problems.append(f"exit code {done.returncode}, expected 1")
        if str(out) not in err or "No space left" not in err:
            problems.append(f"message does not name the folder and the cause: {err!r}")
        if "Traceback" in err:
            problems.append("traceback")
        partial = data_rows(out / "sweep.csv")
        # room again: move what was written to a real disk and resume there
        moved = work / "full-disk-resumed"
        moved.mkdir()
        for name in ("sweep.csv", "timing.csv"):
            if (out / name).is_file():
                (moved / name).write_bytes((out / name).read_bytes())
        litter_left = [p for p in litter(out) if p != ".sweep.lock"]
    if litter_left:
        problems.append(f"litter {litter_left}")
    resumed = subprocess.run(sweep_command(moved, config, "serial"), capture_output=True,
                             env=fast, timeout=600)
    ref = subprocess.run(sweep_command(work / "full-disk-reference", config, "serial"),
                         capture_output=True, env=fast, timeout=600)
    if resumed.returncode != 0 or ref.returncode != 0 or \
            (moved / "sweep.csv").read_bytes() != \
            (work / "full-disk-reference" / "sweep.csv").read_bytes():
        problems.append("the resumed table differs from an uninterrupted one")
    problems.extend([] if partial else ["no row was kept before the disk filled"])
    return problems


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=6, help="kills per mode")
    p.add_argument("--modes", default="serial,pool,dask")
    p.add_argument("--samples", type=int, default=40, help="environments (x2 variants)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--real", action="store_true", help="run the closed loop, not a stand-in")
    p.add_argument("--work", help="folder for the runs (default: a temporary one)")
    args = p.parse_args(argv)
    rng = random.Random(args.seed)
    env = child_env(args.real)
    ok = True
    with tempfile.TemporaryDirectory(prefix="auvlab-faults-") as tmp:
        work = Path(args.work or tmp)
        work.mkdir(parents=True, exist_ok=True)
        config = work / "sweep.toml"
        config.write_text(SPEC_TOML.format(samples=args.samples))
        print(f"{'mode':7} {'signal':8} {'after s':>7} {'rc':>4} {'rows':>9} "
              f"{'orphans':>7} {'pipes':>6}  problems")
        ref = reference_run(work, config, env)
        for mode in args.modes.split(","):
            t0 = time.monotonic()
            c = campaign(work, config, mode, args.rounds, rng, ref, env)
            for k in c.kills:
                print(f"{k.mode:7} {k.signal:8} {k.after:7.2f} {k.rc!s:>4} "
                      f"{k.rows_before:>4}>{k.rows_after:<4} {len(k.orphans):>7} "
                      f"{'closed' if k.pipes_closed else 'HELD':>6}  "
                      f"{'; '.join(k.problems + (['traceback'] if k.traceback else []))}")
                if k.traceback:
                    print("    " + k.stderr[-3000:].replace("\n", "\n    "))
            print(f"{mode}: final table {'identical' if c.identical else 'DIFFERS'} after "
                  f"{len(c.kills)} kills and {c.resumes} resume(s); litter: "
                  f"{c.litter or 'none'}; {time.monotonic() - t0:.1f} s")
            ok &= c.ok
        problems = concurrent(work, config, ref.read_bytes(), env)
        print(f"concurrent sweeps into one folder: {'; '.join(problems) or 'ok'}")
        ok &= not problems
        disk = full_disk(work, env)
        print("full disk (64 KiB tmpfs): " + ("skipped (cannot mount here)" if disk is None
                                              else "; ".join(disk) or "ok"))
        ok &= not disk
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    if sys.argv[1:2] == ["child"]:
        sys.exit(child(sys.argv[2:]))
    sys.exit(main())
