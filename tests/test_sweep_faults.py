"""Sweeps under faults and concurrency (issue 13): the folder lock, torn rows, temporary
files, a full disk, the worker cap, Dask addresses and timeouts, and the short form of
benchmarks/fault_injection.py (random SIGINT / SIGTERM / SIGKILL, resumed each time)."""

from __future__ import annotations

import errno
import importlib.util
import logging
import os
import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from auvlab.cli import main
from auvlab.errors import ParameterError
from auvlab.studies.sweep import run_sweep, spec_from_mapping
from auvlab.studies.sweep.backends import (
    DaskBackend,
    NoWorkersError,
    ProcessBackend,
    SchedulerUnreachableError,
    SerialBackend,
    check_scheduler_address,
    make_backend,
    usable_cores,
)
from auvlab.studies.sweep.cases import Case
from auvlab.studies.sweep.engine import AppendedTable, read_table
from auvlab.studies.sweep.folder import (
    FolderLock,
    OutputWriteError,
    SweepLockedError,
    remove_temporaries,
)

ROOT = Path(__file__).resolve().parents[1]
SMALL: dict[str, Any] = {
    "sweep": {"design": "random", "samples": 3, "seed": 11},
    "waves": {"height": {"min": 0.5, "max": 1.5}, "period": {"min": 4.0, "max": 8.0}},
    "run": {"duration": 15.0},
    "metrics": {"window": [5.0, 15.0]},
    "guidance": [{"law": "mpc"}, {"law": "los", "lookahead": 5.0}],
}
TOML = """[sweep]
design = "random"
samples = 3
seed = 11
[waves]
height = { min = 0.5, max = 1.5 }
period = { min = 4.0, max = 8.0 }
[run]
duration = 15.0
[metrics]
window = [5.0, 15.0]
[[guidance]]
law = "mpc"
[[guidance]]
law = "los"
lookahead = 5.0
"""


def fake_metrics(case: Case) -> dict[str, Any]:
    w = case.scenario.waves
    factor = 1.0 if case.law == "mpc" else 2.0
    return {"stop_reason": "duration", "ms_delta_r": factor * w.height * w.period,
            "rms_window_y_e": w.height / factor, "qp_failures": 0.0}


class StopAfter:
    def __init__(self, n: int) -> None:
        self.n, self.calls = n, 0

    def __call__(self, case: Case) -> dict[str, Any]:
        self.calls += 1
        if self.calls > self.n:
            raise KeyboardInterrupt
        return fake_metrics(case)


def spec() -> Any:
    return spec_from_mapping(SMALL)


def fresh_table(tmp_path: Path) -> bytes:
    run_sweep(spec(), tmp_path / "fresh", evaluate=fake_metrics)
    return (tmp_path / "fresh" / "sweep.csv").read_bytes()


# ------------------------------------------------------------------ the folder lock
HOLD = ("import sys, time; from auvlab.studies.sweep.folder import FolderLock; "
        "FolderLock(sys.argv[1]).acquire(); print('held', flush=True); time.sleep(60)")


def test_second_sweep_into_a_folder_is_refused_naming_the_holder(tmp_path: Path) -> None:
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        with pytest.raises(SweepLockedError) as err:
            run_sweep(spec(), tmp_path, evaluate=fake_metrics)
        assert f"pid {holder.pid}" in str(err.value) and str(tmp_path) in str(err.value)
        assert not (tmp_path / "sweep.csv").exists()  # refused before writing anything
        holder.kill()  # a dead holder's lock is released by the kernel: taken over
        holder.wait()
        out = run_sweep(spec(), tmp_path, evaluate=fake_metrics)
        assert out.computed == 6
        assert not (tmp_path / ".sweep.lock").exists()
    finally:
        holder.kill()
        holder.wait()


def test_cli_refuses_a_locked_folder_with_exit_2(tmp_path: Path, capsys: Any) -> None:
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path / "out")],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        (tmp_path / "s.toml").write_text(TOML)
        code = main(["sweep", "--config", str(tmp_path / "s.toml"), "--out",
                     str(tmp_path / "out"), "--workers", "1", "--no-report"])
        err = capsys.readouterr().err
        assert code == 2
        assert f"pid {holder.pid}" in err and "in use by another sweep" in err
        assert "Traceback" not in err
    finally:
        holder.kill()
        holder.wait()


def test_lock_is_reentrant_in_one_process(tmp_path: Path) -> None:
    with FolderLock(tmp_path), FolderLock(tmp_path):
        assert (tmp_path / ".sweep.lock").read_text().startswith(f"pid={os.getpid()} ")
    assert not (tmp_path / ".sweep.lock").exists()


# ------------------------------------------------------------------ rows and litter
def test_incomplete_row_with_a_final_newline_is_recomputed(tmp_path: Path) -> None:
    reference = fresh_table(tmp_path)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec(), out, evaluate=StopAfter(4))
    path = out / "sweep.csv"
    lines = path.read_text().splitlines()
    assert len(lines) == 5 and lines[0].endswith(",row_check")
    # the torn row: the right number of cells, most of them empty, a newline
    cells = lines[2].split(",")
    keep = len(cells) // 3
    lines[2] = ",".join(cells[:keep] + [""] * (len(cells) - keep))
    lines[3] = lines[3].replace(",ok,", ",garbage,")
    path.write_text("\n".join(lines) + "\n")
    kept = read_table(path)
    assert len(kept) == 2  # rows 2 and 3 refused
    counter = StopAfter(100)
    resumed = run_sweep(spec(), out, evaluate=counter)
    assert (resumed.reused, resumed.computed, counter.calls) == (2, 4, 4)
    assert path.read_bytes() == reference


def test_temporaries_of_killed_writes_are_removed(tmp_path: Path) -> None:
    litter = [tmp_path / ".sweep.csv.0123456789ab.tmp", tmp_path / ".timing.csv.a1b2c3d4e5f6.tmp",
              tmp_path / "errors" / ".x.txt.abcdefabcdef.tmp",
              tmp_path / ".auvlab-write-test-zz"]
    keep = [tmp_path / ".mine.tmp", tmp_path / "notes.txt"]
    for p in litter + keep:
        p.parent.mkdir(exist_ok=True)
        p.write_text("x")
    run_sweep(spec(), tmp_path, evaluate=fake_metrics)
    assert [p for p in litter if p.exists()] == []
    assert all(p.exists() for p in keep)
    assert remove_temporaries(tmp_path) == []


def test_full_disk_is_an_error_naming_the_folder_and_resumes(tmp_path: Path,
                                                            monkeypatch: Any) -> None:
    reference = fresh_table(tmp_path)
    out = tmp_path / "out"
    calls = {"n": 0}
    original = AppendedTable.append

    def append(self: AppendedTable, rows: Any) -> None:
        calls["n"] += 1
        if calls["n"] == 5:  # the third batch of sweep.csv (timing.csv appends too)
            raise OSError(errno.ENOSPC, "No space left on device")
        original(self, rows)

    monkeypatch.setattr(AppendedTable, "append", append)
    with pytest.raises(OutputWriteError) as err:
        run_sweep(spec(), out, evaluate=fake_metrics)
    assert str(out) in str(err.value) and "No space left on device" in str(err.value)
    assert err.value.errno == errno.ENOSPC
    monkeypatch.setattr(AppendedTable, "append", original)
    resumed = run_sweep(spec(), out, evaluate=fake_metrics)
    assert (resumed.reused, resumed.computed) == (2, 4)
    assert (out / "sweep.csv").read_bytes() == reference
    assert not list(out.rglob("*.tmp"))


def test_cli_full_disk_exit_1_without_traceback(tmp_path: Path, monkeypatch: Any,
                                                capsys: Any) -> None:
    import auvlab.studies.sweep.worker as worker

    monkeypatch.setattr(worker, "make_evaluator", lambda engine="python": fake_metrics)

    def fsync(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", fsync)  # the first fsync of any write
    (tmp_path / "s.toml").write_text(TOML)
    code = main(["sweep", "--config", str(tmp_path / "s.toml"), "--out",
                 str(tmp_path / "out"), "--workers", "1", "--no-report", "--engine", "python"])
    err = capsys.readouterr().err
    assert code == 1
    assert str(tmp_path / "out") in err and "No space left on device" in err
    assert "Traceback" not in err
    assert not list((tmp_path / "out").rglob("*.tmp"))


def test_fsync_before_rename(tmp_path: Path, monkeypatch: Any) -> None:
    import auvlab.results.io as io

    events: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(io.os, "fsync", lambda fd: (events.append("fsync"),
                                                    real_fsync(fd))[1])

    monkeypatch.setattr(io.os, "replace", lambda a, b: (events.append("rename"),
                                                        real_replace(a, b))[1])
    from auvlab.studies.sweep.table import write_rows

    write_rows(tmp_path / "t.csv", [{"a": "1"}], ["a"])
    assert events[:2] == ["fsync", "rename"]  # data, rename, then the folder (fsync)
    assert events[2:] == ["fsync"]


# ------------------------------------------------------------------ workers
def test_worker_count_is_capped_at_cores_and_cases(caplog: Any) -> None:
    caplog.set_level(logging.INFO, logger="auvlab")
    backend = make_backend(64)
    cores = usable_cores()
    if cores == 1:
        assert isinstance(backend, SerialBackend)
    else:
        assert isinstance(backend, ProcessBackend) and backend.workers == cores
    assert f"--workers 64 capped at {cores}" in caplog.text
    with pytest.raises(ParameterError, match="--workers"):
        make_backend(0)
    pool = ProcessBackend(8)
    results = [r for b in pool.run_batches(fake_metrics, spec_cases(2)) for r in b]
    assert len(results) == 2 and pool.name == "process:2"
    assert "--workers 8 capped at 2 (2 cases)" in caplog.text


def killed_by_the_kernel(case: Case) -> dict[str, Any]:
    """The third case's worker is killed from outside, as the out-of-memory killer does
    (on Dask: at every attempt, until distributed gives up)."""
    if case.index == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return fake_metrics(case)


def test_a_worker_killed_from_outside_ends_the_sweep_with_a_named_error(
        tmp_path: Path) -> None:
    from auvlab.studies.sweep import WorkerLostError

    out = tmp_path / "out"
    with pytest.raises(WorkerLostError, match="worker process died.*resume"):
        run_sweep(spec(), out, backend=ProcessBackend(2, batch_size=1),
                  evaluate=killed_by_the_kernel)
    kept = read_table(out / "sweep.csv") if (out / "sweep.csv").exists() else []
    assert all(r["case_id"] for r in kept)  # whatever finished is whole
    assert not list(out.glob(".*.tmp"))  # no litter
    # resumed without the fault, the table is the uninterrupted one
    run_sweep(spec(), out, evaluate=fake_metrics)
    assert (out / "sweep.csv").read_bytes() == fresh_table(tmp_path)


def test_dask_workers_killed_by_a_batch_end_the_sweep_with_a_named_error(
        tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    from auvlab.studies.sweep import DaskBackend, WorkerLostError

    out = tmp_path / "out"
    with pytest.raises(WorkerLostError, match="KilledWorker.*resume"):
        run_sweep(spec(), out, backend=DaskBackend(n_workers=1, batch_size=1),
                  evaluate=killed_by_the_kernel)  # every attempt
    run_sweep(spec(), out, evaluate=fake_metrics)  # resumed without the fault
    assert (out / "sweep.csv").read_bytes() == fresh_table(tmp_path)


def spec_cases(n: int) -> list[Case]:
    from auvlab.studies.sweep.cases import build_cases

    return build_cases(spec())[:n]


def test_pool_workers_die_when_the_sweep_is_killed(tmp_path: Path) -> None:
    fi = fault_injection()
    (tmp_path / "s.toml").write_text(fi.SPEC_TOML.format(samples=20))
    cmd = fi.sweep_command(tmp_path / "out", tmp_path / "s.toml", "pool")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=fi.child_env(False))
    try:
        assert fi._wait_for(lambda: len(read_table(tmp_path / "out" / "sweep.csv")) > 0, 60)
        workers = fi.descendants(proc.pid)
        assert len(workers) >= 2
        proc.kill()
        proc.communicate(timeout=30)  # the pipes close: no worker holds them
        assert fi._wait_for(lambda: not any(fi.alive(p) for p in workers), 5.0)
    finally:
        proc.kill()
        proc.wait()


# ------------------------------------------------------------------ Dask
@pytest.mark.parametrize("address", ["not-an-address", "tcp://", "tcp://host:0",
                                     "tcp://host:70000", "http://host:8786", "a b:1", ""])
def test_bad_scheduler_address_is_refused(address: str) -> None:
    with pytest.raises(ParameterError, match="--scheduler"):
        check_scheduler_address(address)


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "127.0.0.1:8786",
                                     "tls://sched.example:8786", "tcp://[::1]:8786",
                                     "localhost:1"])
def test_good_scheduler_addresses(address: str) -> None:
    assert check_scheduler_address(address) == address


def test_cli_bad_scheduler_exit_2_before_any_work(tmp_path: Path, capsys: Any) -> None:
    pytest.importorskip("distributed")
    code = main(["sweep", "--scheduler", "not-an-address", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "--scheduler" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_closed_port_fails_after_the_connection_timeout() -> None:
    pytest.importorskip("distributed")
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    backend = DaskBackend(f"tcp://127.0.0.1:{port}", connect_timeout=1.0)
    start = time.monotonic()
    with pytest.raises(SchedulerUnreachableError, match=r"within 1 s"):
        list(backend.run_batches(fake_metrics, spec_cases(1)))
    assert time.monotonic() - start < 10.0


def test_no_worker_for_the_stated_time_ends_the_sweep(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None,
                                  scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                  silence_logs=logging.ERROR) as cluster:
        backend = DaskBackend(cluster.scheduler_address, no_worker_timeout=1.0)
        start = time.monotonic()
        with pytest.raises(NoWorkersError, match="no worker for 1 s"):
            run_sweep(spec(), tmp_path, backend=backend, evaluate=fake_metrics)
        assert time.monotonic() - start < 15.0
    assert not (tmp_path / ".sweep.lock").exists()


# ------------------------------------------------------------------ fault injection
def fault_injection() -> Any:
    path = ROOT / "benchmarks" / "fault_injection.py"
    spec_ = importlib.util.spec_from_file_location("fault_injection", path)
    assert spec_ is not None and spec_.loader is not None
    module = importlib.util.module_from_spec(spec_)
    sys.modules.setdefault("fault_injection", module)
    spec_.loader.exec_module(module)
    return module


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_fault_injection_short_form(tmp_path: Path) -> None:
    """Random SIGINT / SIGTERM / SIGKILL during serial, pool and Dask sweeps, resumed:
    the final table is byte-identical to an uninterrupted serial run; no orphan, no
    litter; two sweeps into one folder; a full tmpfs where it can be mounted."""
    fi = fault_injection()
    rng = random.Random(13)
    env = fi.child_env(False)
    config = tmp_path / "sweep.toml"
    config.write_text(fi.SPEC_TOML.format(samples=10))
    reference = fi.reference_run(tmp_path, config, env)
    modes = [("serial", [signal.SIGTERM, signal.SIGKILL]),
             ("pool", [signal.SIGKILL, signal.SIGINT])]
    try:
        import distributed  # noqa: F401
        modes.append(("dask", [signal.SIGKILL]))
    except ImportError:
        pass
    for mode, signals in modes:
        out = tmp_path / f"faulted-{mode}"
        cmd = fi.sweep_command(out, config, mode)
        reference_rows = {r["case_id"]: r for r in read_table(reference)}
        for sig in signals:
            kill = fi.kill_once(cmd, out, mode, sig, rng.uniform(0.0, 0.5), reference_rows,
                                env, anchor="row")
            assert not kill.problems and not kill.orphans and kill.pipes_closed, kill
            assert not kill.traceback, kill.stderr
        done = subprocess.run(cmd, capture_output=True, env=env, timeout=300)
        assert done.returncode == 0, done.stderr.decode()
        assert (out / "sweep.csv").read_bytes() == reference.read_bytes(), mode
        assert fi.litter(out) == []
    assert fi.concurrent(tmp_path, config, reference.read_bytes(), env) == []
    disk = fi.full_disk(tmp_path, env)
    assert disk in (None, [])
