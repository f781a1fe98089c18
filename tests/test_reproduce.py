"""`auvlab reproduce` and `auvlab follow` end to end on short runs, and bad input."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from auvlab.cli import main
from auvlab.results.io import read_json, write_json
from auvlab.settings.scenario import Scenario
from auvlab.studies.claims import CLAIMS, judge
from auvlab.studies.experiments import PAPER_CASES
from auvlab.studies.report import engine_text, markdown_report, results_json
from auvlab.studies.reproduce import reproduce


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

    strict = json.loads(path.read_text(), parse_constant=reject)  # inf/NaN as strings
    assert strict["cases"]["still_mpc"]["ms_delta_s"] == doc["cases"]["still_mpc"]["ms_delta_s"]
    back = read_json(path)
    for case in PAPER_CASES:  # inf stays inf, NaN stays NaN
        for key, value in doc["cases"][case].items():
            assert back["cases"][case][key] == value or (math.isnan(value) and
                                                        math.isnan(back["cases"][case][key]))
    assert set(back["units"]["cases"]) == set(doc["cases"]["still_mpc"])
    assert back["units"]["cases"]["convergence_time_y_e"] == "s"
    assert back["units"]["measurements"]["still_mpc.overshoot_position"] == "m"


def test_the_verdicts_are_the_judge_of_the_measurements_in_results_json(short_reproduction,
                                                                        tmp_path):
    """results.json holds the numbers every claim was judged on: judging them again gives
    the same verdicts, and moving one across its threshold flips the claim."""
    r = short_reproduction
    doc = read_json(write_json(tmp_path / "r.json", results_json(r)))
    again = judge(doc["measurements"])
    assert [v.verdict for v in again] == [c["verdict"] for c in doc["claims"]]
    assert [c["id"] for c in doc["claims"]] == [c.id for c in CLAIMS]
    values = dict(doc["measurements"])
    values["reduction.wave_los1.ms_delta_s"] = 50.0  # paper: 49 %
    values["reduction.wave_los2.ms_delta_s"] = 90.0
    ms_s = {v.id: v for v in judge(values)}["ms_delta_s_reduction"]
    assert ms_s.verdict == "yes (vs LOS-1 only)"
    values["still_mpc.overshoot_position"] = 0.0501
    assert {v.id: v.verdict for v in judge(values)}["mpc_no_overshoot"] == "no"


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
    # the whole case by default: 25 s at T = 0.1 s is 251 samples
    assert cmp_["engines"] == ["python", "c"] and cmp_["samples"] == 251
    assert cmp_["whole_case"] and cmp_["span_s"] == cmp_["case_span_s"] == [0.0, 25.0]
    assert cmp_["max_abs_position_difference_m"] <= 1e-6
    # each engine's own solver and clock are not compared; whether a step failed is
    assert cmp_["not_compared"] == ["qp_iterations", "qp_time"]
    assert "qp_time" not in cmp_["per_signal"] and "qp_iterations" not in cmp_["per_signal"]
    assert "qp_status" in cmp_["per_signal"] and "y_e" in cmp_["per_signal"]
    assert cmp_["worst_signal"] not in cmp_["not_compared"]
    assert cmp_["max_abs_difference"] <= 1e-6  # only comparable signals, all within round-off
    doc = results_json(r)
    assert doc["engine_comparison"]["max_abs_position_difference_m"] == \
        cmp_["max_abs_position_difference_m"]
    md = markdown_report(r)
    assert "over 0-25 s, the whole case (251 samples)" in md
    assert "qp_iterations and qp_time not compared" in md
    # without --time-solvers the step time is the runs' own and cvxpy is not timed
    steps = len(r.trajectories["still_mpc"]) + len(r.trajectories["wave_mpc"])
    assert r.mpc_timing["runs"]["steps"] == r.mpc_timing["daqp"]["steps"] == steps
    assert r.mpc_timing["runs"]["solver"] == r.mpc_timing["daqp"]["solver"] == "daqp"
    assert r.mpc_timing["cvxpy"]["steps"] == 0
    assert "| daqp, in the runs (python engine) |" in md
    assert "not timed separately (run with --time-solvers)" in md


def test_a_partial_comparison_says_what_span_was_compared(short_reproduction):
    from auvlab.model.path import NaturalCubicSpline
    from auvlab.studies.experiments import paper_scenarios
    from auvlab.studies.reproduce import compare_engines

    r = short_reproduction
    sc = paper_scenarios(r.waypoints, Scenario().with_changes(run={"duration": 25.0}))
    cmp_ = compare_engines("wave_mpc", sc["wave_mpc"], NaturalCubicSpline(r.waypoints),
                           r.trajectories["wave_mpc"], "python", duration=5.0)
    if not cmp_["available"]:
        pytest.skip("the C engine cannot be built here")
    assert cmp_["samples"] == 51 and not cmp_["whole_case"]  # 5 s at T = 0.1 s
    assert cmp_["span_s"] == [0.0, 5.0] and cmp_["case_span_s"] == [0.0, 25.0]
    text = engine_text(replace(r, engine_comparison=cmp_))
    assert "over 0-5 s, of the case's 0-25 s (51 samples)" in text


def _timed_runs(qp_time_s, failures):
    """Trajectories of the two MPC cases with the given qp_time (s) and failure counts."""
    from auvlab.results.trajectory import Trajectory

    return {case: Trajectory({"t": 0.1 * np.arange(len(q)), "qp_time": np.asarray(q)},
                             {"qp_failures": f})
            for case, q, f in zip(("still_mpc", "wave_mpc"), qp_time_s, failures,
                                  strict=True)}


@pytest.mark.parametrize("engine,backend,slot,solver", [
    ("python", "daqp", "daqp", "daqp"),
    ("python", "cvxpy", "cvxpy", "cvxpy (Parameters, CLARABEL)"),
    ("c", "daqp", None, "boxqp (C, two channels)"),  # the C core has its own solver
    ("c", "cvxpy", None, "boxqp (C, two channels)"),
])
def test_the_runs_step_time_is_labelled_with_the_solver_that_ran_it(engine, backend, slot,
                                                                    solver):
    from auvlab.studies.reproduce import run_timing

    # 1..8 ms over the two cases: median 4.5 ms; p95 (linear) at rank 0.95 * 7 = 6.65,
    # 7 + 0.65 * (8 - 7) = 7.65 ms; 1 + 2 failures
    trajectories = _timed_runs([[1e-3, 2e-3, 3e-3, 4e-3], [8e-3, 7e-3, 6e-3, 5e-3]], [1, 2])
    timing = run_timing(trajectories, engine, backend)
    runs = timing["runs"]
    assert runs["median_ms"] == pytest.approx(4.5)
    assert runs["p95_ms"] == pytest.approx(7.65)
    assert runs["steps"] == 8 and runs["failures"] == 3
    assert runs["solver"] == solver and runs["source"] == f"the runs ({engine} engine)"
    if slot is not None:  # the Python engine's runs timed the back end that ran them
        assert timing[slot] == runs
    for other in {"daqp", "cvxpy"} - {slot}:
        assert math.isnan(timing[other]["median_ms"]) and timing[other]["steps"] == 0
    assert math.isnan(timing["agreement"]["max_abs_first_move_difference"])


def test_the_c_engines_step_time_is_not_called_daqp(short_reproduction):
    from auvlab.studies.reproduce import run_timing

    r = short_reproduction
    c = replace(r, engine="c", mpc_timing=run_timing(r.trajectories, "c"))
    md = markdown_report(c)
    section = md[md.index("## MPC step time"):md.index("## Engines")]
    assert "| boxqp (C, two channels), in the runs (c engine) |" in section
    assert "daqp" not in section
    assert "Wall time of the guidance step" in section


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
    assert {case: m["engine"] for case, m in doc["meta"].items()} == dict.fromkeys(
        PAPER_CASES, "c")
    cmp_ = doc["engine_comparison"]
    assert cmp_["engines"] == ["c", "python"] and cmp_["span_s"] == [0.0, 12.0]
    assert cmp_["max_abs_position_difference_m"] <= 1e-6
    md = (out / "results.md").read_text()
    assert "python engine over 0-12 s, the whole case" in md
    assert doc["mpc_timing"]["runs"]["solver"] == "boxqp (C, two channels)"
    section = md[md.index("## MPC step time"):md.index("## Engines")]
    assert "| boxqp (C, two channels), in the runs (c engine) |" in section
    assert "daqp" not in section


def test_figures_drawn_by_a_forked_child_or_here_are_the_same(short_reproduction, tmp_path,
                                                              monkeypatch):
    """write_outputs draws Fig. 4 and the rudder figure in a forked child where it can;
    the PNGs equal a serial draw, and a failed child's figures are drawn by the parent."""
    import auvlab.studies.report as rep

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


# ---------------------------------------------------------------- --out checked first
def _bad_out_cases(tmp_path):
    import os

    existing = tmp_path / "f"
    existing.write_text("")
    cases = [("file", existing), ("device", "/dev/null")]
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    probe = locked / "probe"
    try:
        probe.write_text("")  # root writes anyway: such a folder cannot fail here
        probe.unlink()
    except OSError:
        cases.append(("unwritable", locked / "out"))
    if os.geteuid() != 0:
        assert len(cases) == 3
    return cases


@pytest.mark.parametrize("kind", ["file", "device", "unwritable"])
def test_a_bad_out_is_refused_before_any_case_runs(kind, tmp_path, capsys, monkeypatch):
    import auvlab.studies.reproduce as rep

    cases = dict(_bad_out_cases(tmp_path))
    if kind not in cases:
        pytest.skip("running as root: a chmod 500 folder is writable")
    ran = []
    monkeypatch.setattr(rep, "choose_path", lambda *a, **k: ran.append(a))
    out = cases[kind]
    code = main(["reproduce", "--out", str(out), "--no-figures"])
    captured = capsys.readouterr()
    assert code == 2
    assert "--out" in captured.err and str(out) in captured.err
    assert "Traceback" not in captured.err + captured.out
    assert ran == []  # not even the path was planned
    assert not list(tmp_path.rglob("results.json")) and not list(tmp_path.rglob("*.csv"))


def test_fixed_path_and_the_papers_path_exclude_each_other(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["reproduce", "--fixed-path", "--path", "paper", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--fixed-path" in err and "--path paper" in err and not out.exists()


# ---------------------------------------------------------------- the paper's path 1
def _independent_max_curvature(waypoints):
    """Max curvature of the natural cubic spline through the waypoints (knots at the
    integers, eqs. 1-8), from scipy's spline and its derivatives: |r' x r''| / |r'|^3."""
    from scipy.interpolate import CubicSpline

    w = np.asarray(waypoints, dtype=float)
    spline = CubicSpline(np.arange(len(w)), w, bc_type="natural")
    s = np.linspace(0.0, len(w) - 1.0, 20 * 1000 * (len(w) - 1) + 1)
    d1, d2 = spline(s, 1), spline(s, 2)
    return float(np.max(np.linalg.norm(np.cross(d1, d2), axis=1)
                        / np.linalg.norm(d1, axis=1) ** 3))


def test_the_papers_path_is_the_feasible_pso_run_of_greatest_curvature():
    from auvlab.planning.planner import plan_path
    from auvlab.settings.planner import PlannerSettings
    from auvlab.studies.paths import PATH_CLEARANCE, paper_path

    # short runs (40 generations) so that the test is fast; seed 2 of these curves most
    # but clips the seabed, so the choice must also skip an infeasible run
    settings = PlannerSettings(clearance=PATH_CLEARANCE, generations=40)
    chosen = paper_path(0, settings=settings)
    assert [run["seed"] for run in chosen.runs] == [0, 1, 2]  # seed..seed+2, as `plan --runs`
    plans = {s: plan_path(settings.with_changes(method="pso"), seed=s) for s in (0, 1, 2)}
    kappa = {s: _independent_max_curvature(p.waypoints) for s, p in plans.items()}
    feasible = [s for s, p in plans.items() if p.feasible and p.dense.feasible]
    assert feasible and [run["feasible"] for run in chosen.runs] == [s in feasible
                                                                     for s in (0, 1, 2)]
    best = max(feasible, key=kappa.get)
    others = [kappa[s] for s in feasible if s != best]
    assert all(kappa[best] - k > 1e-4 for k in others)  # a clear winner at this sampling
    assert chosen.method == "pso" and chosen.seed == best and chosen.choice == "paper"
    assert chosen.waypoints == plans[best].waypoints.tolist()
    assert chosen.max_curvature == pytest.approx(kappa[best], rel=1e-4)


def _engine():
    from auvlab.engine import engine_status

    return "c" if engine_status()[0] else "python"


def test_cli_reproduce_follows_the_papers_path_and_says_so(tmp_path):
    engine = _engine()
    out = tmp_path / "paper"
    assert main(["reproduce", "--path", "paper", "--out", str(out), "--duration", "4",
                 "--engine", engine, "--no-figures", "--compare-case", "none"]) == 0
    doc = read_json(out / "results.json")
    followed = doc["path"]["followed"]
    assert followed["choice"] == "paper" and followed["method"] == "pso"
    feasible = [run for run in followed["runs"] if run["feasible"]]
    assert followed["seed"] == max(feasible, key=lambda run: run["max_curvature"])["seed"]
    assert followed["max_curvature"] == pytest.approx(
        _independent_max_curvature(doc["path"]["waypoints"]), rel=1e-4)
    md = (out / "results.md").read_text()
    assert f"Path followed: PSO, seed {followed['seed']}" in md and "--path paper" in md


# ---------------------------------------------------------------- exit codes
def test_strict_exits_1_when_a_claim_is_not_reproduced_and_keeps_the_results(tmp_path,
                                                                             capsys):
    out = tmp_path / "strict"
    argv = ["reproduce", "--fixed-path", "--duration", "4", "--engine", _engine(),
            "--no-figures", "--compare-case", "none", "--out", str(out)]
    assert main(argv) == 0  # 4 s runs reproduce few claims: a finding, not a failure
    doc = read_json(out / "results.json")
    assert any(not c["verdict"].startswith("yes") for c in doc["claims"])
    captured = capsys.readouterr()
    assert "## Claims" in captured.out and "claims reproduced:" in captured.out
    assert "[6/6]" in captured.err and "## Claims" not in captured.err
    assert main([*argv, "--strict"]) == 1
    assert "not reproduced" in capsys.readouterr().err


def test_a_diverged_case_exits_3_after_writing_the_results(tmp_path, monkeypatch, capsys):
    import auvlab.engine

    real = auvlab.engine.simulate

    def diverging(scenario, path, **kwargs):
        tr = real(scenario, path, **kwargs)
        if scenario.name == "wave_los1":
            tr.meta.update(stop_reason="diverged", divergence="t = 3.0 s: |y_e| > 1 km")
        return tr

    monkeypatch.setattr(auvlab.engine, "simulate", diverging)
    out = tmp_path / "div"
    assert main(["reproduce", "--fixed-path", "--duration", "4", "--engine", _engine(),
                 "--no-figures", "--compare-case", "none", "--out", str(out)]) == 3
    assert (out / "results.json").exists()
    assert "wave_los1 diverged: t = 3.0 s" in capsys.readouterr().err


def test_reproduce_refuses_a_bad_path_choice_before_any_work(monkeypatch):
    import auvlab.studies.paths as paths
    from auvlab.errors import ParameterError

    monkeypatch.setattr(paths, "paper_path", lambda *a, **k: pytest.fail("planned"))
    with pytest.raises(ParameterError, match="path"):
        reproduce(path="path1")
    with pytest.raises(ParameterError, match="fixed_path"):
        reproduce(path="paper", fixed_path=True)
    with pytest.raises(ParameterError, match="seed"):
        reproduce(path="paper", seed=-1)


def test_a_failed_write_is_exit_1_naming_the_folder(tmp_path, monkeypatch, capsys):
    import errno

    import auvlab.studies.report as report

    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(report, "write_json", full_disk)
    out = tmp_path / "full"
    assert main(["reproduce", "--fixed-path", "--duration", "3", "--engine", _engine(),
                 "--no-figures", "--compare-case", "none", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "--out" in err and str(out) in err and "No space left" in err
    assert "Traceback" not in err


def test_each_case_records_the_engine_that_ran_it(short_reproduction, tmp_path):
    r = short_reproduction
    assert {c: tr.meta["engine"] for c, tr in r.trajectories.items()} == dict.fromkeys(
        PAPER_CASES, "python")
    doc = read_json(write_json(tmp_path / "r.json", results_json(r)))
    assert doc["engine"] == "python"
    assert {c: m["engine"] for c, m in doc["meta"].items()} == dict.fromkeys(
        PAPER_CASES, "python")


# ---------------------------------------------------------------- --time-solvers
def test_cli_reproduce_times_both_back_ends_on_the_states_met(tmp_path):
    """--time-solvers: both Python back ends timed on every fourth state of the two MPC
    runs (4 s at T = 0.1 s: 41 samples each, 82 states, rows 0, 4, ..., 80: 21), both with
    positive finite times, no failure, the same first moves; the runs' own time kept."""
    engine = _engine()
    out = tmp_path / "timed"
    assert main(["reproduce", "--fixed-path", "--duration", "4", "--engine", engine,
                 "--time-solvers", "--no-figures", "--compare-case", "none",
                 "--out", str(out)]) == 0
    doc = read_json(out / "results.json")
    timing = doc["mpc_timing"]
    for backend, solver in (("daqp", "daqp"), ("cvxpy", "cvxpy (Parameters, CLARABEL)")):
        t = timing[backend]
        assert math.isfinite(t["median_ms"]) and t["median_ms"] > 0, backend
        assert math.isfinite(t["p95_ms"]) and t["p95_ms"] >= t["median_ms"], backend
        assert t["steps"] == 21 and t["failures"] == 0, backend
        assert t["solver"] == solver
        assert t["source"].startswith("timed on the states the MPC met")
    # two exact solvers of one QP (the cvxpy answer polished on its active set)
    assert 0 <= timing["agreement"]["max_abs_first_move_difference"] <= 1e-6
    runs = timing["runs"]
    assert runs["steps"] == 82 and runs["source"] == f"the runs ({engine} engine)"
    assert runs["solver"] == ("boxqp (C, two channels)" if engine == "c" else "daqp")
    assert doc["wall_time_s"]["mpc_timing"] > 0
    # the claim of Sec. 6 is judged on the slowest of the runs and the two back ends
    m = doc["measurements"]
    assert m["timing.daqp_median_ms"] == timing["daqp"]["median_ms"]
    assert m["timing.cvxpy_median_ms"] == timing["cvxpy"]["median_ms"]
    assert m["timing.runs_median_ms"] == runs["median_ms"]
    assert m["timing.step_ms"] == max(timing["daqp"]["median_ms"],
                                      timing["cvxpy"]["median_ms"], runs["median_ms"])
    md = (out / "results.md").read_text()
    section = md[md.index("## MPC step time"):md.index("## Engines")]
    rows = [ln for ln in section.splitlines() if ln.startswith("| ") and "solver" not in ln]
    assert [ln.split(" | ")[0] for ln in rows] == [
        f"| {runs['solver']}, in the runs ({engine} engine)",
        "| daqp, timed on the states the MPC met",
        "| cvxpy (Parameters, CLARABEL), timed on the states the MPC met"]
    assert all(ln.split(" | ")[3] == str(steps) for ln, steps in
               zip(rows, (82, 21, 21), strict=True))
    assert "not timed separately" not in section


# ---------------------------------------------------------------- stale figures
def test_no_figures_removes_the_figures_of_an_earlier_run(tmp_path, capsys):
    """Figures left by an earlier run would disagree with the new tables: --no-figures
    removes them (and only them) and says so in one stderr line."""
    out = tmp_path / "again"
    out.mkdir()
    figures = ("fig3_still_water.png", "fig4_waves.png", "rudder_statistics.png")
    for name in (*figures, "mine.png"):
        (out / name).write_bytes(b"\x89PNG earlier run")
    assert main(["reproduce", "--fixed-path", "--duration", "3", "--engine", _engine(),
                 "--no-figures", "--compare-case", "none", "--out", str(out)]) == 0
    assert [p.name for p in out.glob("*.png")] == ["mine.png"]  # not ours: kept
    assert (out / "results.json").exists()
    err = capsys.readouterr().err
    [line] = [ln for ln in err.splitlines() if "removed" in ln]
    assert line.startswith("--no-figures: removed ") and all(n in line for n in figures)
    # nothing to remove: no line
    assert main(["reproduce", "--fixed-path", "--duration", "3", "--engine", _engine(),
                 "--no-figures", "--compare-case", "none", "--out", str(out)]) == 0
    assert "removed" not in capsys.readouterr().err
