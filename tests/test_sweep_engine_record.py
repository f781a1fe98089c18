"""The engine a sweep ran on is recorded in its folder, and a resume on the other engine is
refused before any work (auvlab.studies.sweep.engine, auvlab sweep --engine)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from auvlab.cli import main
from auvlab.settings.toml_io import parse_toml
from auvlab.studies.sweep import (
    EngineMismatchError,
    evaluator_engine,
    make_evaluator,
    run_sweep,
    simulate_case,
    spec_from_mapping,
)
from auvlab.studies.sweep.cases import Case
from auvlab.studies.sweep.table import read_rows

#: The small sweep of these tests, as the CLI reads it from a file and as the Python API
#: takes it (one definition: the mapping is the parsed file).
TOML = """[sweep]
design = "random"
samples = 2
seed = 4
[waves]
height = {min = 0.5, max = 1.5}
[run]
duration = 15.0
[metrics]
window = [5.0, 15.0]
[[guidance]]
law = "mpc"
Delta_L = 0.5
[[guidance]]
law = "los"
lookahead = 5.0
"""
SMALL: dict[str, Any] = parse_toml(TOML)


def fake_metrics(case: Case) -> dict[str, Any]:
    """A cheap stand-in for the closed loop (engine unknown to the sweep)."""
    return {"stop_reason": "duration", "ms_delta_r": case.scenario.waves.height}


class Counter:
    """fake_metrics that counts its calls."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, case: Case) -> dict[str, Any]:
        self.calls += 1
        return fake_metrics(case)


def spec(**changes: Any) -> Any:
    return spec_from_mapping({**SMALL, **changes})


def recorded(out: Path) -> Any:
    return json.loads((out / "sweep.json").read_text())["engine"]


def test_the_evaluators_engine_is_known() -> None:
    assert evaluator_engine(simulate_case) == "python"
    assert evaluator_engine(make_evaluator("python")) == "python"
    assert evaluator_engine(make_evaluator("c")) == "c"
    assert evaluator_engine(fake_metrics) is None


def test_engine_in_sweep_json_timing_csv_and_outcome(tmp_path: Path) -> None:
    out = run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="python")
    assert out.engine == "python" and recorded(tmp_path) == "python"
    timing = read_rows(tmp_path / "timing.csv")
    assert len(timing) == 4 and {r["engine"] for r in timing} == {"python"}
    assert (tmp_path / "timing.csv").read_text().splitlines()[0].split(",")[:4] == \
        ["case_id", "variant", "backend", "engine"]
    # the definition is still all there beside it
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert data["samples"] == 2 and data["metrics"]["window"] == ["5.0", "15.0"]


def test_unknown_evaluator_records_no_engine(tmp_path: Path) -> None:
    out = run_sweep(spec(), tmp_path, evaluate=fake_metrics)
    assert out.engine is None and recorded(tmp_path) is None
    assert all("engine" not in r for r in read_rows(tmp_path / "timing.csv"))


def test_bad_engine_name_is_refused(tmp_path: Path) -> None:
    from auvlab.errors import ParameterError

    with pytest.raises(ParameterError, match="engine"):
        run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="fortran")
    assert not (tmp_path / "sweep.csv").exists()


def test_resume_on_the_other_engine_is_refused_before_any_work(tmp_path: Path) -> None:
    run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="c")
    files = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    counter = Counter()
    # one more sample: 2 new cases would run, 4 rows of the c engine would be reused
    with pytest.raises(EngineMismatchError) as info:
        run_sweep(spec(sweep={**SMALL["sweep"], "samples": 3}), tmp_path, evaluate=counter,
                  engine="python")
    assert counter.calls == 0
    text = str(info.value)
    assert "--engine python" in text and "started on the c engine" in text
    assert "--engine c" in text and "new --out" in text and "4 case(s)" in text
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    assert after == files  # nothing written, moved or deleted (the lock file is gone too)


def test_same_engine_resumes(tmp_path: Path) -> None:
    run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="c")
    counter = Counter()
    out = run_sweep(spec(sweep={**SMALL["sweep"], "samples": 3}), tmp_path, evaluate=counter,
                    engine="c")
    assert (out.reused, out.computed, counter.calls) == (4, 2, 2)
    assert {r["engine"] for r in read_rows(tmp_path / "timing.csv")} == {"c"}


def _forget_engine(out: Path, *, timing_too: bool) -> None:
    """Make ``out`` look like a folder of an earlier version: no "engine" in sweep.json
    (and, with ``timing_too``, no engine column in timing.csv either)."""
    data = json.loads((out / "sweep.json").read_text())
    del data["engine"]
    (out / "sweep.json").write_text(json.dumps(data))
    if timing_too:
        lines = (out / "timing.csv").read_text().splitlines()
        col = lines[0].split(",").index("engine")
        kept = [",".join(c for i, c in enumerate(ln.split(",")) if i != col) for ln in lines]
        (out / "timing.csv").write_text("\n".join(kept) + "\n")


def test_folder_without_the_field_is_resumed(tmp_path: Path) -> None:
    """A folder of an earlier version (neither sweep.json nor timing.csv name the engine):
    unknown, accepted, and it stays unknown (its rows' engine cannot be claimed)."""
    run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="python")
    _forget_engine(tmp_path, timing_too=True)
    counter = Counter()
    out = run_sweep(spec(), tmp_path, evaluate=counter, engine="c")
    assert (out.reused, counter.calls) == (4, 0) and recorded(tmp_path) is None


def test_the_timing_rows_name_the_engine_when_sweep_json_does_not(tmp_path: Path) -> None:
    run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="python")
    _forget_engine(tmp_path, timing_too=False)
    with pytest.raises(EngineMismatchError, match="--engine python to resume"):
        run_sweep(spec(), tmp_path, evaluate=Counter(), engine="c")


def test_unknown_engine_of_this_run_keeps_the_record(tmp_path: Path) -> None:
    """A run of unknown engine (a custom evaluator) resumes, and does not erase the
    folder's engine: a later resume on the other engine is still refused."""
    run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="c")
    out = run_sweep(spec(sweep={**SMALL["sweep"], "samples": 3}), tmp_path,
                    evaluate=Counter())  # engine unknown
    assert (out.reused, out.computed) == (4, 2) and recorded(tmp_path) == "c"
    with pytest.raises(EngineMismatchError, match="started on the c engine"):
        run_sweep(spec(sweep={**SMALL["sweep"], "samples": 4}), tmp_path,
                  evaluate=Counter(), engine="python")


def test_no_reusable_row_lets_the_other_engine_start_afresh(tmp_path: Path) -> None:
    """Rows of another definition are moved aside, not reused: no mixing, no refusal."""
    run_sweep(spec(), tmp_path, evaluate=fake_metrics, engine="c")
    changed = spec(run={"duration": 16.0})
    out = run_sweep(changed, tmp_path, evaluate=fake_metrics, engine="python")
    assert (out.reused, out.computed, out.stale) == (0, 4, 4)
    assert recorded(tmp_path) == "python"


def _cli(tmp_path: Path, monkeypatch: Any, engine: str) -> list[str]:
    """The sweep command on ``engine`` with the fake evaluator (no closed loop, no C
    build: the engine choice itself is stubbed)."""
    import auvlab.cli.sweep as cli_sweep
    import auvlab.studies.sweep.worker as worker

    monkeypatch.setattr(worker, "make_evaluator", lambda engine="python": fake_metrics)
    monkeypatch.setattr(cli_sweep, "choose_engine", lambda args: engine)
    (tmp_path / "s.toml").write_text(TOML)
    return ["sweep", "--config", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out"),
            "--workers", "1", "--no-report"]


def test_cli_refuses_a_resume_on_the_other_engine_with_exit_2(tmp_path: Path,
                                                              monkeypatch: Any,
                                                              capsys: Any) -> None:
    assert main(_cli(tmp_path, monkeypatch, "c")) == 0
    assert recorded(tmp_path / "out") == "c"
    before = (tmp_path / "out" / "sweep.csv").read_bytes()
    capsys.readouterr()
    assert main(_cli(tmp_path, monkeypatch, "python")) == 2
    err = capsys.readouterr().err
    assert "auvlab: error: --engine python" in err
    assert "started on the c engine" in err and "--engine c" in err and "new --out" in err
    assert "Traceback" not in err and "cases (" not in err  # no progress: nothing ran
    assert (tmp_path / "out" / "sweep.csv").read_bytes() == before
    assert recorded(tmp_path / "out") == "c"
    assert main(_cli(tmp_path, monkeypatch, "c")) == 0  # the engine it was started with
