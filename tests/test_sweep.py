"""Robustness sweeps (auvlab.studies.sweep, auvlab sweep): sampling, backends, resume, failures."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from auvlab.cli import main
from auvlab.errors import ParameterError
from auvlab.studies.sweep import (
    DaskBackend,
    MissingDependencyError,
    ProcessBackend,
    SerialBackend,
    build_cases,
    load_sweep,
    run_sweep,
    settings,
    simulate_case,
    spec_from_mapping,
    summary_markdown,
    write_report,
)
from auvlab.studies.sweep.cases import Case
from auvlab.studies.sweep.table import read_rows

# two environments x (MPC, LOS-5) = 4 short closed-loop runs (~0.2 s each)
SMALL: dict[str, Any] = {
    "sweep": {"design": "random", "samples": 2, "seed": 11},
    "waves": {"height": {"min": 0.5, "max": 1.5}, "period": {"min": 4.0, "max": 8.0},
              "direction": {"min": 0.0, "max": 6.283185307179586}},
    "plant": {"hydro_scale": {"min": 0.8, "max": 1.2}},
    "run": {"duration": 15.0},
    "metrics": {"window": [5.0, 15.0]},
    "guidance": [{"law": "mpc", "Delta_L": 0.5}, {"law": "los", "lookahead": 5.0}],
}


def small_spec(**sweep: Any) -> Any:
    data = {**SMALL, "sweep": {**SMALL["sweep"], **sweep}}
    return spec_from_mapping(data)


def fake_metrics(case: Case) -> dict[str, Any]:
    """A cheap stand-in for the closed loop: MPC halves LOS's rudder mean square."""
    w = case.scenario.waves
    factor = 1.0 if case.law == "mpc" else 2.0
    return {"stop_reason": "duration", "ms_delta_r": factor * w.height * w.period,
            "rms_window_y_e": w.height / factor, "mpc_step_median_ms": 0.1}


def failing_metrics(case: Case) -> dict[str, Any]:
    """Fails on sample 1's MPC case, otherwise like :func:`fake_metrics`."""
    if case.sample == 1 and case.law == "mpc":
        raise RuntimeError("injected failure\nsecond line")
    return fake_metrics(case)


class Counter:
    """Counts calls and optionally interrupts after ``stop_after`` of them."""

    def __init__(self, stop_after: int | None = None) -> None:
        self.ids: list[str] = []
        self.stop_after = stop_after

    def __call__(self, case: Case) -> dict[str, Any]:
        if self.stop_after is not None and len(self.ids) == self.stop_after:
            raise KeyboardInterrupt
        self.ids.append(case.case_id)
        return fake_metrics(case)


# ------------------------------------------------------------------ backends
@pytest.mark.slow
def test_serial_process_and_dask_give_the_same_table(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    spec = small_spec()
    serial = run_sweep(spec, tmp_path / "serial", backend=SerialBackend())
    pool = run_sweep(spec, tmp_path / "pool", backend=ProcessBackend(2))
    dask = run_sweep(spec, tmp_path / "dask", backend=DaskBackend(n_workers=2))
    assert serial.computed == pool.computed == dask.computed == 4
    assert serial.errors == 0
    text = (tmp_path / "serial" / "sweep.csv").read_bytes()
    assert (tmp_path / "pool" / "sweep.csv").read_bytes() == text
    assert (tmp_path / "dask" / "sweep.csv").read_bytes() == text
    rows = serial.rows
    assert [r["variant"] for r in rows] == ["mpc", "los5", "mpc", "los5"]
    assert rows[0]["setting_id"] == rows[1]["setting_id"] != rows[2]["setting_id"]
    for r in rows:
        assert r["status"] == "ok"
        assert math.isfinite(float(r["ms_delta_r"])) and float(r["propulsive_energy"]) > 0
        assert "mpc_step_median_ms" not in r  # wall time stays out of sweep.csv
    timing = read_rows(tmp_path / "dask" / "timing.csv")
    assert {r["backend"] for r in timing} == {"dask:local"} and len(timing) == 4


# ------------------------------------------------------------------ resume
def test_interrupted_sweep_resumes_without_recomputing(tmp_path: Path) -> None:
    spec = small_spec(samples=3)
    first = Counter(stop_after=2)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path, evaluate=first)
    partial = read_rows(tmp_path / "sweep.csv")
    assert [r["case_id"] for r in partial] == first.ids  # finished cases were saved

    second = Counter()
    out = run_sweep(spec, tmp_path, evaluate=second)
    all_ids = [c.case_id for c in build_cases(spec)]
    assert sorted(second.ids) == sorted(set(all_ids) - set(first.ids))
    assert (out.reused, out.computed) == (2, 4)

    fresh = run_sweep(spec, tmp_path / "fresh", evaluate=fake_metrics)
    assert (tmp_path / "sweep.csv").read_bytes() == (tmp_path / "fresh" / "sweep.csv").read_bytes()
    assert fresh.rows == out.rows

    third = Counter()
    again = run_sweep(spec, tmp_path, evaluate=third)
    assert third.ids == [] and again.reused == 6


def test_more_samples_reuse_the_first_ones(tmp_path: Path) -> None:
    run_sweep(small_spec(samples=2), tmp_path, evaluate=fake_metrics)
    counter = Counter()
    out = run_sweep(small_spec(samples=3), tmp_path, evaluate=counter)
    assert (out.reused, len(counter.ids)) == (4, 2)


def test_changed_definition_never_reuses_stale_rows(tmp_path: Path) -> None:
    run_sweep(small_spec(), tmp_path, evaluate=fake_metrics)
    changed = spec_from_mapping({**SMALL, "run": {"duration": 16.0}})
    counter = Counter()
    out = run_sweep(changed, tmp_path, evaluate=counter)
    assert len(counter.ids) == 4 and out.reused == 0 and out.stale == 4
    assert len(read_rows(tmp_path / "sweep.stale.csv")) == 4
    assert {r["run.duration"] for r in read_rows(tmp_path / "sweep.csv")} == {"16.0"}


# ------------------------------------------------------------------ failures
def test_failed_case_is_recorded_with_its_error(tmp_path: Path) -> None:
    spec = small_spec()
    out = run_sweep(spec, tmp_path, evaluate=failing_metrics)
    assert out.errors == 1 and len(out.rows) == 4
    bad = [r for r in out.rows if r["status"] != "ok"]
    assert len(bad) == 1
    assert bad[0]["status"] == "error" and bad[0]["sample"] == "1"
    assert bad[0]["error"] == "RuntimeError: injected failure second line"
    assert "ms_delta_r" not in bad[0]
    assert "injected failure" in (tmp_path / "errors" / f"{bad[0]['case_id']}.txt").read_text()
    # kept on resume, recomputed on request
    assert run_sweep(spec, tmp_path, evaluate=Counter()).computed == 0
    counter = Counter()
    retried = run_sweep(spec, tmp_path, evaluate=counter, retry_failed=True)
    assert counter.ids == [bad[0]["case_id"]] and retried.errors == 0


def test_invalid_generated_scenario_is_recorded(tmp_path: Path) -> None:
    # a real closed-loop case whose metrics window holds no samples fails inside the worker
    spec = spec_from_mapping({**SMALL, "sweep": {"samples": 1, "seed": 0},
                              "run": {"duration": 2.0}, "metrics": {"window": [1.95, 1.99]}})
    out = run_sweep(spec, tmp_path, backend=ProcessBackend(2), evaluate=simulate_case)
    assert [r["status"] for r in out.rows] == ["error", "error"]
    assert all("window" in r["error"] for r in out.rows)


# ------------------------------------------------------------------ sampling
def test_samples_are_reproducible_and_within_the_ranges() -> None:
    data = {**SMALL, "sweep": {"samples": 60, "seed": 5},
            "waves": {**SMALL["waves"], "kind": ["regular", "irregular"],
                      "seed": {"min": 10, "max": 20}},
            "gains": {"k1": [0.4, 0.6, 0.8]}}
    spec = spec_from_mapping(data)
    a, b = settings(spec), settings(spec_from_mapping(data))
    assert a == b
    ranges = {ax.name: ax for ax in spec.axes}
    for s in a:
        for name in ("waves.height", "waves.period", "waves.direction", "plant.hydro_scale"):
            lo, hi = ranges[name].values
            assert lo <= s[name] <= hi
        assert s["waves.kind"] in ("regular", "irregular")
        assert isinstance(s["waves.seed"], int) and 10 <= s["waves.seed"] <= 20
        assert s["gains.k1"] in (0.4, 0.6, 0.8)
    assert len({s["waves.height"] for s in a}) == 60  # really random
    assert len({s["gains.k1"] for s in a}) == 3
    other = settings(spec_from_mapping({**data, "sweep": {"samples": 60, "seed": 6}}))
    assert other != a
    prefix = settings(spec_from_mapping({**data, "sweep": {"samples": 10, "seed": 5}}))
    assert prefix == a[:10]
    cases = build_cases(spec)
    assert len(cases) == 120 and len({c.case_id for c in cases}) == 120
    assert cases[0].scenario.waves.height == a[0]["waves.height"]
    assert cases[1].scenario.guidance.los.lookahead == 5.0


def test_random_defaults_are_irregular_seas_with_a_seed_each() -> None:
    spec = spec_from_mapping({"sweep": {"samples": 5}, "run": {"duration": 30.0}})
    s = settings(spec)
    assert {x["waves.kind"] for x in s} == {"irregular"}
    assert len({x["waves.seed"] for x in s}) == 5
    assert [v.label for v in spec.variants] == ["mpc", "los5", "los15"]


def test_grid_design() -> None:
    spec = spec_from_mapping({
        "sweep": {"design": "grid"}, "run": {"duration": 30.0},
        "waves": {"height": {"min": 0.5, "max": 1.5, "num": 3}, "seed": [1, 2]},
        "plant": {"hydro_scale": 1.1}})
    s = settings(spec)
    assert len(s) == 6 and spec.n_settings() == 6
    assert sorted({x["waves.height"] for x in s}) == [0.5, 1.0, 1.5]
    assert {x["plant.hydro_scale"] for x in s} == {1.1}
    assert len(build_cases(spec)) == 18


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize(("data", "field"), [
    ({"wave": {}}, "wave"),
    ({"sweep": {"sample": 3}}, "sweep.sample"),
    ({"waves": {"heigth": 1.0}}, "waves.heigth"),
    ({"waves": {"height": {"min": 0.5, "max": 30.0}}}, "waves.height.max"),
    ({"waves": {"height": {"min": 1.5, "max": 0.5}}}, "waves.height.max"),
    ({"waves": {"height": {"min": 0.5, "mx": 1.0}}}, "waves.height.mx"),
    ({"plant": {"hydro_scale": [1.0, 9.0]}}, "plant.hydro_scale[1]"),
    ({"metrics": {"windw": [0, 1]}}, "metrics.windw"),
    ({"metrics": {"window": [300.0, 400.0]}}, "metrics.window"),
    ({"guidance": [{"law": "pid"}]}, "guidance[0].law"),
    ({"guidance": [{"law": "los", "lookahed": 5.0}]}, "guidance[0].los.lookahed"),
    ({"guidance": [{"law": "los", "lookahead": -1.0}]}, "guidance[0].los.lookahead"),
    ({"sweep": {"design": "grid"}, "waves": {"height": {"min": 0.5, "max": 1.0}}},
     "waves.height.num"),
    ({"sweep": {"samples": 0}}, "sweep.samples"),
    ({"sweep": {"samples": 2}, "waves": {"seed": 1}}, "sweep"),  # two identical samples
])
def test_bad_definitions_name_the_key(data: dict[str, Any], field: str) -> None:
    with pytest.raises(ParameterError) as info:
        build_cases(spec_from_mapping(data))
    assert info.value.field == field


def test_bad_config_fails_before_any_work(tmp_path: Path, capsys: Any) -> None:
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[waves]\nperiod = {min = 4.0, max = 99.0}\n")
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(cfg), "--out", str(out)]) == 2
    assert "waves.period.max" in capsys.readouterr().err
    assert not out.exists()


def test_missing_dask_is_a_clear_error(monkeypatch: Any) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MissingDependencyError, match=r"auvlab\[dask\]"):
        DaskBackend()


# ------------------------------------------------------------------ report and CLI
def test_summary_reports_paired_reduction(tmp_path: Path) -> None:
    out = run_sweep(small_spec(samples=3), tmp_path, evaluate=fake_metrics)
    text = summary_markdown(out.rows)
    line = next(x for x in text.splitlines() if x.startswith("| `ms_delta_r` |"))
    assert "50 [50, 50] (3/3)" in line  # MPC = LOS / 2 on every sea
    line = next(x for x in text.splitlines() if x.startswith("| `rms_window_y_e` |"))
    assert "-100 [-100, -100] (0/3)" in line
    paths = write_report(tmp_path, out.rows)
    assert [p.name for p in paths] == ["summary.md", "distributions.png", "robustness.png"]
    assert paths[1].read_bytes()[:4] == b"\x89PNG"


def test_cli_sweep_from_toml(tmp_path: Path, capsys: Any) -> None:
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(
        '[sweep]\nsamples = 1\nseed = 2\n[run]\nduration = 15.0\n'
        '[metrics]\nwindow = [5.0, inf]\n'
        '[waves]\nheight = {min = 0.5, max = 1.0}\n'
        '[[guidance]]\nlaw = "mpc"\nDelta_L = 0.5\n'
        '[[guidance]]\nlaw = "los"\nlookahead = 15.0\n')
    spec = load_sweep(cfg)
    assert [v.label for v in spec.variants] == ["mpc", "los15"]
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(cfg), "--out", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "2/2 cases" in err and "0 failed" in err
    rows = read_rows(out / "sweep.csv")
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert (out / "summary.md").is_file() and (out / "distributions.png").is_file()


def test_docs_example_is_a_valid_definition() -> None:
    import re
    import tomllib

    doc = Path(__file__).resolve().parents[1] / "docs" / "sweep.md"
    if not doc.is_file():
        pytest.skip("docs/sweep.md not present")
    block = re.findall(r"```toml\n(.*?)```", doc.read_text(), re.S)[0]
    spec = spec_from_mapping(tomllib.loads(block))
    assert [v.label for v in spec.variants] == ["mpc", "los5", "los15"]
    assert len(build_cases(spec)) == 3 * spec.samples


# ------------------------------------------------------------------ at scale
def slow_on_sample_1(case: Case) -> dict[str, Any]:
    """Hangs (sleeps 30 s) on sample 1's MPC case, otherwise like fake_metrics."""
    if case.sample == 1 and case.law == "mpc":
        import time

        time.sleep(30.0)
    return fake_metrics(case)


@pytest.mark.parametrize("workers", [1, 2])
def test_case_over_its_timeout_is_recorded_and_the_sweep_goes_on(tmp_path: Path,
                                                                workers: int) -> None:
    import time

    from auvlab.studies.sweep import make_backend

    spec = small_spec(samples=3)
    start = time.perf_counter()
    out = run_sweep(spec, tmp_path, backend=make_backend(workers, timeout=0.5),
                    evaluate=slow_on_sample_1)
    assert time.perf_counter() - start < 20.0  # the 30 s case was cut short
    bad = [r for r in out.rows if r["status"] != "ok"]
    assert len(bad) == 1 and bad[0]["sample"] == "1" and bad[0]["variant"] == "mpc"
    assert bad[0]["error"].startswith("CaseTimeoutError") and "0.5 s" in bad[0]["error"]
    assert [r["status"] for r in out.rows].count("ok") == 5  # the others ran


def test_python_engine_case_times_out_cooperatively_in_a_thread(tmp_path: Path) -> None:
    """No SIGALRM outside the main thread (Dask workers): the closed loop checks the
    deadline itself."""
    import threading

    from auvlab.studies.sweep import execute_case, make_evaluator

    case = build_cases(small_spec(samples=1))[0]
    box: list[Any] = []
    th = threading.Thread(target=lambda: box.append(
        execute_case(make_evaluator("python"), case, timeout=0.05)))
    th.start()
    th.join(60)
    assert box and box[0].status == "error" and "CaseTimeoutError" in box[0].error
    assert box[0].timing["wall_time_s"] < 5.0


def test_bad_timeout_is_refused_before_work() -> None:
    from auvlab.studies.sweep import make_backend

    with pytest.raises(ParameterError, match="--case-timeout"):
        make_backend(1, timeout=0.0)


class KillAfter:
    """Like fake_metrics, but raises KeyboardInterrupt on its n-th call (a kill)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.calls = 0

    def __call__(self, case: Case) -> dict[str, Any]:
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return fake_metrics(case)


def test_interrupted_10000_row_sweep_resumes_without_loss_or_duplicates(
        tmp_path: Path) -> None:
    # The cases run through a cheap stand-in (fake_metrics): what is tested is the table
    # machinery at 10,000 rows, not the closed loop. One uninterrupted run is the
    # reference (its ids are the cases in order, checked against build_cases once).
    spec = spec_from_mapping({**SMALL, "sweep": {"design": "random", "samples": 5000,
                                                 "seed": 3}})
    fresh = run_sweep(spec, tmp_path / "fresh", evaluate=fake_metrics, parquet=False)
    assert fresh.computed == 10000
    case_ids = [r["case_id"] for r in fresh.rows]
    assert case_ids == [c.case_id for c in build_cases(spec)]
    out = tmp_path / "big"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, evaluate=KillAfter(6001), parquet=False)
    csv_path = out / "sweep.csv"
    saved = read_rows(csv_path)
    assert len(saved) == 6000  # appended as they finished
    # a kill in the middle of writing a row leaves a torn last line
    with open(csv_path, "a") as fh:
        fh.write(case_ids[6000] + ",deadbeef,3")
    counter = Counter()
    resumed = run_sweep(spec, out, evaluate=counter)
    assert (resumed.reused, resumed.computed) == (6000, 4000)
    assert len(counter.ids) == len(set(counter.ids)) == 4000
    ids = [r["case_id"] for r in read_rows(csv_path)]
    assert ids == case_ids  # every case once, in case order
    assert csv_path.read_bytes() == (tmp_path / "fresh" / "sweep.csv").read_bytes()
    timing = read_rows(out / "timing.csv")
    assert [r["case_id"] for r in timing] == ids


def test_appending_survives_a_first_batch_of_failures(tmp_path: Path) -> None:
    import zlib

    from auvlab.studies.sweep.engine import AppendedTable, read_table

    path = tmp_path / "t.csv"
    table = AppendedTable(path, ["case_id", "status"], [])
    table.append([{"case_id": "a", "status": "error"}])
    table.append([{"case_id": "b", "status": "ok", "ms_delta_r": "0.5"}])
    table.close()
    assert read_table(path) == [{"case_id": "a", "status": "error"},
                                {"case_id": "b", "status": "ok", "ms_delta_r": "0.5"}]
    # while appended, each row ends in the CRC-32 of its other cells (computed here
    # with zlib directly, cells joined by the unit separator)
    lines = path.read_text().splitlines()
    assert lines[0] == "case_id,status,ms_delta_r,row_check"
    us = bytes([31])
    assert lines[2] == f"b,ok,0.5,{zlib.crc32(b'b' + us + b'ok' + us + b'0.5'):08x}"


def typed_metrics(case: Case) -> dict[str, Any]:
    """Outputs of every cell type: a bool, an int, floats with nan and inf, a string;
    sample 1's LOS case fails (its metric cells are empty: nulls in Parquet)."""
    if case.sample == 1 and case.law == "los":
        raise RuntimeError("injected, with a comma, in the message")
    h = case.scenario.waves.height
    return {"stop_reason": "path end" if case.law == "mpc" else "duration",
            "reached_path_end": case.law == "mpc", "n_steps": 150 + case.sample,
            "ms_delta_r": h / 3.0, "settling_time_y_e": math.nan if case.sample else 4.5,
            "max_abs_window_z_e": math.inf if case.sample == 2 else 0.25}


def test_parquet_holds_the_csv_with_typed_columns(tmp_path: Path) -> None:
    """Not skipped: pyarrow is in the test extra. Every cell of sweep.parquet against the
    same cell of sweep.csv, read with the csv module."""
    import csv

    import pyarrow.parquet as pq

    out = run_sweep(small_spec(samples=3), tmp_path, evaluate=typed_metrics)
    assert out.parquet_path == tmp_path / "sweep.parquet" and out.errors == 1
    table = pq.read_table(out.parquet_path)
    with open(tmp_path / "sweep.csv", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        cells = list(reader)
    assert table.column_names == header and table.num_rows == len(cells) == 6
    types = {f.name: str(f.type) for f in table.schema}
    expected = {"case_id": "string", "setting_id": "string", "sample": "int64",
                "variant": "string", "waves.kind": "string", "waves.height": "double",
                "waves.seed": "int64", "guidance.law": "string",
                "guidance.los.lookahead": "double", "guidance.mpc.Delta_L": "double",
                "status": "string", "error": "string", "stop_reason": "string",
                "reached_path_end": "bool", "n_steps": "int64", "ms_delta_r": "double",
                "settling_time_y_e": "double", "max_abs_window_z_e": "double"}
    assert {k: types[k] for k in expected} == expected
    assert set(types.values()) <= {"string", "int64", "double", "bool"}
    parse = {"string": str, "int64": int, "double": float, "bool": lambda c: c == "true"}
    for j, name in enumerate(header):
        got = table.column(name).to_pylist()
        for i, row in enumerate(cells):
            cell = row[j]
            if cell == "":
                assert got[i] is None, (name, i)
                continue
            want = parse[types[name]](cell)
            if isinstance(want, float) and math.isnan(want):
                assert math.isnan(got[i]), (name, i)
            else:
                assert got[i] == want and type(got[i]) is type(want), (name, i)
    # the spot checks the loop cannot make wrong together with the writer
    assert table.column("sample").to_pylist() == [0, 0, 1, 1, 2, 2]
    assert table.column("reached_path_end").to_pylist() == [True, False, True, None,
                                                             True, False]
    assert table.column("max_abs_window_z_e").to_pylist()[4:] == [math.inf, math.inf]
    assert table.column("error").to_pylist()[3] == \
        "RuntimeError: injected, with a comma, in the message"


def test_parquet_keeps_ids_as_strings_when_they_look_like_numbers(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    from auvlab.studies.sweep.table import write_parquet

    rows = [{"case_id": "1234567890123456", "setting_id": "12e4567890123456", "sample": "0",
             "variant": "1", "status": "ok", "x": "1.5"}]
    header = ["case_id", "setting_id", "sample", "variant", "status", "x"]
    table = pq.read_table(write_parquet(tmp_path / "t.parquet", rows, header))
    assert table.to_pylist() == [{"case_id": "1234567890123456",
                                  "setting_id": "12e4567890123456", "sample": 0,
                                  "variant": "1", "status": "ok", "x": 1.5}]


def test_dask_runs_batches_on_a_local_cluster(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    spec = small_spec(samples=30)
    backend = DaskBackend(n_workers=2, processes=False)
    out = run_sweep(spec, tmp_path / "dask", backend=backend, evaluate=fake_metrics)
    assert out.computed == 60
    assert backend.first_batch_size == 4  # ceil(60 / (8 * 2))
    # 2 x 2 batches of 4 go first; a fake case takes microseconds, far below
    # MIN_TASK_SECONDS / 22, so the other 44 cases go in batches of ceil(44 / 2) = 22
    assert backend.last_batch_size == 22
    serial = run_sweep(spec, tmp_path / "serial", evaluate=fake_metrics)
    assert (tmp_path / "dask" / "sweep.csv").read_bytes() == \
        (tmp_path / "serial" / "sweep.csv").read_bytes()
    assert serial.rows == out.rows


def test_c_engine_sweep_gives_the_python_table(tmp_path: Path) -> None:
    from auvlab.engine import engine_status
    from auvlab.studies.sweep import make_evaluator

    if not engine_status()[0]:
        pytest.skip("the C engine cannot be built here")
    spec = small_spec()
    py = run_sweep(spec, tmp_path / "py", evaluate=make_evaluator("python"))
    c = run_sweep(spec, tmp_path / "c", backend=ProcessBackend(2),
                  evaluate=make_evaluator("c"))
    assert [r["case_id"] for r in py.rows] == [r["case_id"] for r in c.rows]
    for a, b in zip(py.rows, c.rows, strict=True):
        assert a.keys() == b.keys() and a["status"] == b["status"] == "ok"
        for key in a:
            try:
                x, y = float(a[key]), float(b[key])
            except ValueError:
                assert a[key] == b[key], key
                continue
            assert x == pytest.approx(y, rel=1e-7, abs=1e-9, nan_ok=True), key


def test_progress_bar_on_a_terminal_and_lines_otherwise() -> None:
    import io

    from auvlab.cli.sweep import ProgressLine
    from auvlab.studies.sweep.engine import SweepProgress

    tty = io.StringIO()
    bar = ProgressLine(tty, tty=True)
    bar(SweepProgress(0, 100, 0, 0, 0.0, None))
    bar(SweepProgress(100, 100, 0, 0, 30.0, None))
    text = tty.getvalue()
    assert "\r\033[K" in text and "[" + "#" * ProgressLine.WIDTH + "]" in text
    assert "200 cases/min" in text and "100/100" in text
    plain = io.StringIO()
    line = ProgressLine(plain, tty=False)
    for i in range(0, 101):
        line(SweepProgress(i, 100, 0, 0, i / 10, None))
    lines = plain.getvalue().splitlines()
    assert len(lines) == 11 and "\r" not in plain.getvalue()
    assert "ETA 0:00:05" in lines[5]  # 50 done at 10 per s, 50 to go


def test_confidence_intervals_against_hand_values() -> None:
    from auvlab.studies.sweep.report import t_interval, wilson_interval

    lo, hi = wilson_interval(8, 10)  # Wilson (1927) score interval, z = 1.96
    assert (lo, hi) == (pytest.approx(0.4902, abs=1e-4), pytest.approx(0.9433, abs=1e-4))
    assert wilson_interval(0, 5)[0] == 0.0 and wilson_interval(5, 5)[1] == 1.0
    # the interval always holds the observed share, exactly 0 or 1 at the ends (rounding
    # of centre +- half used to miss 1 by an ulp: a 10,000-case sweep's figure then
    # failed on a negative error bar)
    for n in range(1, 400):
        for k in (0, 1, n // 2, n - 1, n):
            lo, hi = wilson_interval(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0, (k, n, lo, hi)
        assert wilson_interval(0, n)[0] == 0.0 and wilson_interval(n, n)[1] == 1.0
    mean, lo, hi = t_interval(np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    # 3 +- t_{0.975, 4} * sqrt(2.5) / sqrt(5) = 3 +- 2.776445 * 0.707107
    assert mean == 3.0 and lo == pytest.approx(1.03676, abs=1e-5)
    assert hi == pytest.approx(4.96324, abs=1e-5)
    # a non-negative quantity: the interval is cut at 0, the upper end and mean unchanged
    # (mean 0.035, s = 0.05631, t_{0.975, 2} = 4.302653: 0.035 +- 0.13989)
    mean, lo, hi = t_interval(np.array([0.001, 0.004, 0.1]), lower_bound=0.0)
    assert mean == pytest.approx(0.035) and lo == 0.0
    assert hi == pytest.approx(0.035 + 4.302653 * 0.0563116 / math.sqrt(3), rel=1e-5)
    assert t_interval(np.array([0.001, 0.004, 0.1]))[1] < 0.0  # uncut


def test_robustness_section_bins_the_sampled_axes(tmp_path: Path) -> None:
    def metrics(case: Case) -> dict[str, Any]:
        h = case.scenario.waves.height
        fail = case.law == "los" and h > 1.25  # LOS fails in the high seas
        return {"stop_reason": "duration", "max_abs_window_y_e": 2.0 if fail else 0.2,
                "max_abs_window_z_e": 0.1, "rms_window_y_e": h, "rms_window_z_e": 0.1,
                "ms_delta_r": 0.01}

    out = run_sweep(small_spec(samples=40), tmp_path, evaluate=metrics)
    text = summary_markdown(out.rows)
    assert "## Robustness" in text and "### wave height H (m)" in text
    from auvlab.studies.sweep.report import robustness_table

    table = robustness_table(out.rows)
    height = [e for e in table if e["axis"] == "waves.height"]
    assert all(e["success"] == 1.0 for e in height if e["variant"] == "mpc")
    top = next(e for e in height[::-1] if e["variant"] == "los5")
    lo, hi = top["bin"]
    inside = [float(r["waves.height"]) for r in out.rows
              if r["variant"] == "los5" and lo <= float(r["waves.height"]) <= hi]
    assert top["n"] == len(inside) and top["successes"] == sum(h <= 1.25 for h in inside)
    assert top["success"] < 1.0 and height[1]["success"] == 1.0  # lowest bin, LOS
    assert sum(e["n"] for e in table if e["axis"] == "waves.height") == 80


def test_empty_robustness_bins_are_left_out_and_counted(tmp_path: Path) -> None:
    """Two environments: each sampled axis has its two values at the ends of its range of
    values, so of four equal-width bins the first and the last hold one case each (per
    variant) and the middle two none."""
    out = run_sweep(small_spec(samples=2), tmp_path, evaluate=fake_metrics)
    text = summary_markdown(out.rows)
    assert "(n=0)" not in text
    sections = text.split("### ")[1:]
    assert [s.splitlines()[0] for s in sections] == [
        "wave height H (m)", "wave period T (s)", "model-uncertainty scale (plant / model)"]
    for section in sections:
        success = [line for line in section.splitlines() if "| success |" in line]
        assert len(success) == 2  # the two single-case bins are kept
        assert all(line.count("(n=1)") == 2 for line in success)  # mpc and los5
        assert "2 of 4 bins held no case and are left out." in section
    # enough environments to fill every bin: no note
    many = run_sweep(small_spec(samples=40), tmp_path / "many", evaluate=fake_metrics)
    assert "left out" not in summary_markdown(many.rows)


def test_report_without_figures_deletes_the_earlier_ones(tmp_path: Path) -> None:
    from auvlab.studies.sweep import remove_stale_report

    out = run_sweep(small_spec(samples=3), tmp_path, evaluate=fake_metrics)
    write_report(tmp_path, out.rows)
    assert (tmp_path / "distributions.png").is_file() and (tmp_path / "robustness.png").is_file()
    paths = write_report(tmp_path, out.rows, figures=False)
    assert [p.name for p in paths] == ["summary.md"]
    assert not (tmp_path / "distributions.png").exists()
    assert not (tmp_path / "robustness.png").exists()
    # nothing varies along the robustness axes: no robustness.png, an old one goes
    fixed = spec_from_mapping({**SMALL, "waves": {"direction": {"min": 0.0, "max": 3.0}},
                               "plant": {}})
    fixed_rows = run_sweep(fixed, tmp_path / "fixed", evaluate=fake_metrics).rows
    (tmp_path / "fixed" / "robustness.png").write_bytes(b"old")
    names = [p.name for p in write_report(tmp_path / "fixed", fixed_rows)]
    assert "robustness.png" not in names and not (tmp_path / "fixed" / "robustness.png").exists()
    # the whole report
    assert remove_stale_report(tmp_path) == ["summary.md"]
    assert not (tmp_path / "summary.md").exists() and (tmp_path / "sweep.csv").is_file()


def _fake_cli(tmp_path: Path, monkeypatch: Any, *extra: str) -> list[str]:
    import auvlab.studies.sweep.worker as worker

    monkeypatch.setattr(worker, "make_evaluator", lambda engine="python": fake_metrics)
    return ["sweep", "--samples", "3", "--duration", "15", "--out", str(tmp_path / "out"),
            "--workers", "1", "--engine", "python", *extra]


def test_cli_no_figures_and_no_report_delete_the_stale_report(tmp_path: Path,
                                                              monkeypatch: Any,
                                                              capsys: Any) -> None:
    out = tmp_path / "out"
    assert main(_fake_cli(tmp_path, monkeypatch)) == 0
    assert {p.name for p in out.glob("*.png")} == {"distributions.png", "robustness.png"}
    assert "of an earlier run" not in capsys.readouterr().err
    assert main(_fake_cli(tmp_path, monkeypatch, "--no-figures")) == 0
    err = capsys.readouterr().err
    assert not list(out.glob("*.png")) and (out / "summary.md").is_file()
    notes = [line for line in err.splitlines() if "of an earlier run" in line]
    assert len(notes) == 1
    assert "distributions.png, robustness.png" in notes[0] and "--no-figures" in notes[0]
    assert main(_fake_cli(tmp_path, monkeypatch, "--no-figures")) == 0  # nothing to delete
    assert "of an earlier run" not in capsys.readouterr().err
    assert main(_fake_cli(tmp_path, monkeypatch, "--no-report")) == 0
    err = capsys.readouterr().err
    assert not (out / "summary.md").exists() and (out / "sweep.csv").is_file()
    notes = [line for line in err.splitlines() if "of an earlier run" in line]
    assert len(notes) == 1 and "summary.md" in notes[0] and "--no-report" in notes[0]


def test_default_window_follows_a_short_duration() -> None:
    from auvlab.studies.sweep import default_spec

    assert default_spec().metrics.window == (20.0, math.inf)  # 200 s runs
    assert default_spec(duration=40.0).metrics.window == (20.0, math.inf)
    assert default_spec(duration=10.0).metrics.window == (5.0, math.inf)
    assert default_spec(duration=30.0).metrics.window == (15.0, math.inf)
    # an override re-derives it; the shortest of a swept duration counts
    assert default_spec().with_overrides(duration=10.0).metrics.window == (5.0, math.inf)
    swept = spec_from_mapping({"sweep": {"samples": 3}, "run": {"duration": [12.0, 50.0]}})
    assert swept.metrics.window == (6.0, math.inf)
    # a window the file gives is kept as given
    given = spec_from_mapping({"sweep": {"samples": 3}, "run": {"duration": 30.0},
                               "metrics": {"window": [20.0, math.inf]}})
    assert given.metrics.window == (20.0, math.inf)


def test_cli_short_duration_runs_with_the_default_window(tmp_path: Path, monkeypatch: Any,
                                                         capsys: Any) -> None:
    import json

    args = _fake_cli(tmp_path, monkeypatch, "--no-report")
    args[args.index("--duration") + 1] = "10"
    assert main(args) == 0
    data = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert data["metrics"]["window"] == ["5.0", "inf"]


def test_window_after_the_duration_says_how_to_fix_it(tmp_path: Path, capsys: Any) -> None:
    cfg = tmp_path / "s.toml"
    cfg.write_text("[sweep]\nsamples = 2\n[metrics]\nwindow = [20.0, inf]\n")
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(cfg), "--duration", "10", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "metrics.window = [20.0, inf] is not allowed" in err
    assert "t_start < run.duration = 10 s" in err
    assert "window = [t_start, inf] under [metrics]" in err and "t_start < 10" in err
    assert "--duration" in err and "above t_start = 20 s" in err
    assert not out.exists()  # refused before any work


def test_help_names_every_output_file(capsys: Any) -> None:
    assert main(["sweep", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for name in ("sweep.csv", "sweep.parquet", "timing.csv", "sweep.json", "summary.md",
                 "distributions.png", "robustness.png"):
        assert name in text, name
    assert "pyarrow" in text


# The sizing rule of Dask batches with numbers (not timed). A case of the default sweep
# (200 s, stopping at the path end, 40-component sea) on the C engine took 17.9-21.5 ms,
# the cheapest variant 17.9 ms, one process alone on the 2-core machine (two busy workers
# take longer each, which only helps); benchmarks/bench_sweep.py --dask-overhead measured
# 1 ms (idle machine) to 3-5 ms (loaded) between two tasks on a worker (docs/sweep.md).
CASE_COST_C = 0.018  # s
CASE_COST_PYTHON = 1.0  # s, far below the Python engine's 4 s for a 200 s case
TASK_OVERHEAD = 0.005  # s


@pytest.mark.parametrize(("samples", "case_cost"), [
    (8, CASE_COST_C),  # auvlab sweep's default: 24 cases
    (3334, CASE_COST_C),  # the 10,000-case robustness study
    (8, CASE_COST_PYTHON),
])
def test_dask_batches_of_the_default_sweep_outweigh_the_task_cost_20_times(
        samples: int, case_cost: float) -> None:
    from auvlab.studies.sweep.backends import (
        DASK_BATCH_CAP,
        DASK_TASKS_PER_WORKER,
        MIN_TASK_SECONDS,
        adapted_batch_size,
        batch_size_for,
    )

    assert MIN_TASK_SECONDS >= 20 * TASK_OVERHEAD
    workers, n = 2, samples * 3  # MPC, LOS-5, LOS-15 per environment
    first = batch_size_for(n, workers, DASK_TASKS_PER_WORKER, DASK_BATCH_CAP)
    assert first == {24: 2, 10002: 256}[n]  # ceil(n / 16), at most 256
    rest = n - 2 * workers * first  # the first 2 x 2 batches go at the first size
    if rest <= 0:
        return
    size = adapted_batch_size(first, rest, workers, [case_cost, 1.5 * case_cost])
    assert size * case_cost >= 20 * TASK_OVERHEAD
    tasks = math.ceil(rest / size)
    assert tasks >= workers  # every worker still gets work
    if n == 24 and case_cost == CASE_COST_C:
        assert size == 6  # ceil(0.1 / 0.018): 3 tasks for the 16 cases left
    if case_cost == CASE_COST_PYTHON:
        assert size == first  # slow cases: the count-based size is already enough


def test_adapted_batch_size_bounds() -> None:
    from auvlab.studies.sweep.backends import adapted_batch_size

    assert adapted_batch_size(2, 100, 2, []) == 2  # nothing measured yet
    assert adapted_batch_size(2, 100, 2, [math.nan, 0.0]) == 2  # no usable time
    assert adapted_batch_size(2, 100, 2, [0.01, 0.5]) == 10  # the cheapest: 0.1 / 0.01
    assert adapted_batch_size(2, 100, 2, [1e-6]) == 50  # every worker keeps a batch
    assert adapted_batch_size(2, 10_000, 2, [1e-6], cap=256) == 256
    assert adapted_batch_size(8, 100, 2, [0.05]) == 8  # never below the first size
    # the lower quartile, not the minimum: one run that stopped at once (5 ms) among
    # 1 s cases leaves the batches as they were (it would have made 20 cases of 1 s)
    assert adapted_batch_size(2, 100, 2, [0.005] + [1.0] * 20) == 2
    assert adapted_batch_size(2, 100, 2, [0.02, 0.01, 0.04, 0.05, 0.03]) == 5  # 0.1 / 0.02
