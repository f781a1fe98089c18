"""`auvlab reproduce` and `auvlab follow` end to end on short runs, and bad input."""

import json

import pytest

from auvlab.cli import main
from auvlab.results.io import write_json
from auvlab.studies.experiments import PAPER_CASES
from auvlab.studies.reproduce import judge_claims, reproduce, results_json


@pytest.fixture(scope="module")
def short_reproduction():
    return reproduce(fixed_path=True, duration=25.0, window_start=5.0)


def test_reproduce_measures_every_case_and_judges_every_claim(short_reproduction, tmp_path):
    r = short_reproduction
    assert list(r.metrics) == list(PAPER_CASES)
    for m in r.metrics.values():
        for key in ("convergence_time_y_e", "overshoot_z_e", "rms_y_e", "ms_delta_s",
                    "is_delta_r_whole_run", "boundary_layer_share"):
            assert key in m
    assert {c.verdict for c in r.claims} <= {"yes", "no", "direction only",
                                             "yes (vs LOS-1 only)", "yes (vs LOS-2 only)"}
    assert len(r.claims) == 14
    doc = results_json(r)
    assert set(doc["cases"]) == set(PAPER_CASES)
    path = write_json(tmp_path / "r.json", doc)

    def reject(token):
        raise AssertionError(f"non-standard JSON token {token}")

    strict = json.loads(path.read_text(), parse_constant=reject)  # inf/NaN written as null
    assert strict["cases"]["still_mpc"]["ms_delta_s"] == doc["cases"]["still_mpc"]["ms_delta_s"]


def test_claim_verdicts_follow_the_numbers(short_reproduction):
    r = short_reproduction
    red = {k: dict(v) for k, v in r.reductions.items()}
    for los in ("wave_los1", "wave_los2"):
        red[los]["ms_delta_s"] = 50.0  # paper: 49 %
    claims = judge_claims(r.metrics, red, r.mpc_timing, r.trajectories, r.window)
    ms_s = [c for c in claims if "mean square of the horizontal" in c.statement][0]
    assert ms_s.verdict == "yes"
    red["wave_los2"]["ms_delta_s"] = 90.0
    claims = judge_claims(r.metrics, red, r.mpc_timing, r.trajectories, r.window)
    ms_s = [c for c in claims if "mean square of the horizontal" in c.statement][0]
    assert ms_s.verdict == "yes (vs LOS-1 only)"
    for los in ("wave_los1", "wave_los2"):
        red[los]["ms_delta_s"] = 90.0
    claims = judge_claims(r.metrics, red, r.mpc_timing, r.trajectories, r.window)
    ms_s = [c for c in claims if "mean square of the horizontal" in c.statement][0]
    assert ms_s.verdict == "direction only"
    for los in ("wave_los1", "wave_los2"):
        red[los]["ms_delta_s"] = -10.0
    claims = judge_claims(r.metrics, red, r.mpc_timing, r.trajectories, r.window)
    assert [c for c in claims if "mean square of the horizontal" in c.statement][0].verdict == "no"


def test_cli_reproduce_writes_every_output(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["reproduce", "--out", str(out), "--fixed-path", "--duration", "12"]) == 0
    for name in ("results.json", "results.md", "fig3_still_water.png", "fig4_waves.png",
                 "rudder_statistics.png"):
        assert (out / name).stat().st_size > 0, name
    for case in PAPER_CASES:
        assert (out / "trajectories" / f"{case}.csv").exists()
    doc = json.loads((out / "results.json").read_text())
    assert set(doc["cases"]) == set(PAPER_CASES)
    md = (out / "results.md").read_text()
    claims_rows = [ln for ln in md.splitlines() if ln.startswith(("| 5.", "| 6 "))]
    assert len(claims_rows) == 14
    for row in claims_rows:  # five cells each: pipes inside a cell are escaped
        assert len(row.replace("\\|", "").strip("|").split("|")) == 5, row
    assert "| metric | " + " | ".join(PAPER_CASES) + " |" in md
    assert md.count("| 5.3 |") == 5 and "| 6 |" in md
    err = capsys.readouterr().err
    assert "[6/6]" in err


def test_cli_follow_runs_one_case(tmp_path):
    out = tmp_path / "f"
    assert main(["follow", "--case", "wave_los1", "--duration", "8", "--out", str(out)]) == 0
    assert (out / "trajectory.csv").exists() and (out / "follow.png").exists()
    metrics = json.loads((out / "metrics.json").read_text())["metrics"]
    assert metrics["final_time"] == pytest.approx(8.0)


@pytest.mark.parametrize("argv,field", [
    (["follow", "--duration", "-1"], "run.duration"),
    (["follow", "--lookahead", "0"], "los.lookahead"),
    (["follow", "--hydro-scale", "50"], "plant.hydro_scale"),
    (["reproduce", "--duration", "0"], "run.duration"),
])
def test_cli_rejects_bad_input_before_any_work(argv, field, tmp_path, capsys):
    out = tmp_path / "never"
    assert main([*argv, "--out", str(out)]) == 2
    assert field in capsys.readouterr().err
    assert not out.exists()


def test_cli_rejects_unknown_toml_keys(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[gains]\nk99 = 1.0\n")
    assert main(["follow", "--config", str(cfg), "--out", str(tmp_path / "x")]) == 2
    assert "gains.k99" in capsys.readouterr().err


def test_reproduce_reports_the_engine_difference(short_reproduction):
    r = short_reproduction
    cmp_ = r.engine_comparison
    assert r.engine == "python" and cmp_["case"] == "wave_mpc"
    if not cmp_["available"]:  # no C compiler here: the reason is reported instead
        assert cmp_["reason"]
        return
    assert cmp_["engines"] == ["python", "c"] and cmp_["samples"] == 201
    assert cmp_["max_abs_position_difference_m"] <= 1e-6
    assert "qp_time" not in cmp_["per_signal"]
    doc = results_json(r)
    assert doc["engine_comparison"]["max_abs_position_difference_m"] == \
        cmp_["max_abs_position_difference_m"]
    # without --time-solvers the step time is the runs' own and cvxpy is not timed
    assert r.mpc_timing["daqp"]["steps"] == len(r.trajectories["still_mpc"]) + \
        len(r.trajectories["wave_mpc"])
    assert r.mpc_timing["cvxpy"]["steps"] == 0


def test_cli_reproduce_on_the_c_engine_without_figures(tmp_path):
    from auvlab.engine import engine_status

    if not engine_status()[0]:
        pytest.skip("the C engine cannot be built here")
    out = tmp_path / "c"
    assert main(["reproduce", "--out", str(out), "--fixed-path", "--duration", "12",
                 "--engine", "c", "--no-figures", "--compare-duration", "0"]) == 0
    assert not list(out.glob("*.png"))
    doc = json.loads((out / "results.json").read_text())
    assert doc["engine"] == "c"
    cmp_ = doc["engine_comparison"]
    assert cmp_["engines"] == ["c", "python"] and cmp_["span_s"] == [0.0, 12.0]
    assert cmp_["max_abs_position_difference_m"] <= 1e-6
    assert "python engine over 0-12 s" in (out / "results.md").read_text()


def test_figures_drawn_by_a_forked_child_or_here_are_the_same(short_reproduction, tmp_path,
                                                              monkeypatch):
    """write_outputs draws Fig. 4 and the rudder figure in a forked child where it can;
    the PNGs equal a serial draw, and a failed child's figures are drawn by the parent."""
    import auvlab.studies.reproduce as rep

    serial = rep.write_figures(short_reproduction, tmp_path / "serial")
    rep.write_outputs(short_reproduction, tmp_path / "forked")
    for p in serial:
        assert (tmp_path / "forked" / p.name).read_bytes() == p.read_bytes(), p.name

    class FailedChild:
        exitcode = 1

        def join(self) -> None:
            pass

    monkeypatch.setattr(rep, "_start_figure_child", lambda *a: FailedChild())
    files = rep.write_outputs(short_reproduction, tmp_path / "failed")
    for p in serial:
        assert (tmp_path / "failed" / p.name).read_bytes() == p.read_bytes(), p.name
        assert tmp_path / "failed" / p.name in files
