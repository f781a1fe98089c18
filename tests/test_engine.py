"""The C engine (auvlab.engine: the FMU's core closed_loop.c run in-process) against the
Python reference (auvlab.model.loop.simulate, an independent implementation): the six
paper cases and sweep cases with irregular seas and model uncertainty give the same
trajectory, element-wise on the same time grid (positions within 1e-6 m, every other
signal within auvlab.fmu.cosim.TOLERANCES), with the same meta; plus the build cache and
the fallback to Python when no compiler is available."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvlab import engine
from auvlab.engine import build as engine_build
from auvlab.engine import core as engine_core
from auvlab.fmu.cosim import TOLERANCES
from auvlab.model.loop import simulate
from auvlab.results.trajectory import SIGNALS
from auvlab.settings.scenario import Scenario
from auvlab.studies.experiments import PAPER_CASES, paper_scenario
from auvlab.studies.sweep.cases import build_cases
from auvlab.studies.sweep.spec import default_spec

POSITIONS = ("xi", "eta", "zeta", "x_e", "y_e", "z_e", "xi_P", "eta_P", "zeta_P")

needs_c = pytest.mark.skipif(not engine.engine_status()[0],
                             reason="the C engine cannot be built here")


def assert_same_trajectory(ref, traj) -> None:  # noqa: ANN001
    """Same grid, every signal within its tolerance (but the QP iteration counts, which
    belong to each engine's solver), positions within 1e-6 m, same meta."""
    assert traj.names == ref.names == SIGNALS
    assert len(traj) == len(ref), (len(traj), len(ref))
    np.testing.assert_array_equal(traj.t, ref.t)
    for name in SIGNALS:
        tol = TOLERANCES[name]
        if tol is None:  # qp_time: CPU time in C, wall time in Python
            continue
        if name == "qp_iterations":  # each engine's own solver (C active set, DAQP)
            continue
        worst = float(np.max(np.abs(traj[name] - ref[name]))) if len(ref) else 0.0
        assert worst <= tol, (name, worst, tol)
        if name in POSITIONS:
            assert worst <= 1e-6, (name, worst)
    assert traj.meta == ref.meta


@needs_c
@pytest.mark.slow
@pytest.mark.parametrize("case", PAPER_CASES)
def test_paper_cases_give_the_same_trajectory(case: str) -> None:
    sc = paper_scenario(case)
    ref = simulate(sc)
    traj = engine.simulate(sc, engine="c")
    assert_same_trajectory(ref, traj)
    assert traj.meta["stop_reason"] == "path end" and traj.meta["reached_path_end"]
    assert len(traj) > 1000  # the whole run, not a stub


SWEEP_CASES = build_cases(default_spec(samples=2, seed=5, duration=40.0))


@needs_c
@pytest.mark.parametrize("case", SWEEP_CASES, ids=lambda c: f"{c.sample}-{c.variant}")
def test_sweep_cases_with_waves_and_model_uncertainty(case) -> None:  # noqa: ANN001
    sc = case.scenario
    assert sc.waves.kind == "irregular" and sc.plant.hydro_scale != 1.0
    ref = simulate(sc)
    traj = engine.simulate(sc, engine="c")
    assert_same_trajectory(ref, traj)
    assert ref.meta["stop_reason"] == "duration"
    speed = np.sqrt(ref["u_w"] ** 2 + ref["v_w"] ** 2 + ref["w_w"] ** 2)
    assert float(np.max(speed)) > 0.01  # the sea really acts on the vehicle


@needs_c
@pytest.mark.parametrize("changes", [
    dict(path={"waypoints": ((0.0, 0.0, 4.0), (10.0, -15.0, 6.0), (30.0, -20.0, 5.0))},
         run={"duration": 60.0}, initial={"xi": -6.0, "surge": 0.7}),
    dict(run={"duration": 25.0, "substeps": 4}, plant={"model": "nominal"},
         waves={"kind": "regular", "height": 0.8, "period": 5.0, "water_depth": 15.0}),
    dict(waves={"kind": "irregular", "components": 100, "seed": 2}, run={"duration": 15.0}),
], ids=["short_path_end", "nominal_regular", "100_components"])
def test_other_code_paths(changes: dict) -> None:
    sc = Scenario(name="variant").with_changes(**changes)
    assert_same_trajectory(simulate(sc), engine.simulate(sc, engine="c"))


@needs_c
def test_c_core_refusal_names_the_parameter() -> None:
    sc = Scenario().with_changes(guidance={"mpc": {"Nc": 17, "Np": 20}})
    with pytest.raises(Exception, match="Nc"):
        engine.simulate_c(sc)


def _fresh(monkeypatch: pytest.MonkeyPatch, cache: Path) -> None:
    monkeypatch.setenv("AUVLAB_CACHE_DIR", str(cache))
    monkeypatch.setattr(engine_core, "_LOADED", {})


def test_without_a_compiler_the_default_is_python_with_a_note(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    _fresh(monkeypatch, tmp_path / "empty-cache")
    monkeypatch.setenv("CC", "/nonexistent")
    assert engine.engine_status()[0] is False
    chosen, note = engine.select_engine(None)
    assert chosen == "python"
    assert note is not None and "\n" not in note and "CC=/nonexistent" in note
    with pytest.raises(engine.EngineUnavailableError, match="nonexistent"):
        engine.select_engine("c")
    assert engine.select_engine("python") == ("python", None)
    with pytest.raises(Exception, match="--engine"):
        engine.select_engine("fortran")


def test_cli_falls_back_with_one_line_on_stderr(tmp_path: Path) -> None:
    env = {**os.environ, "CC": "/nonexistent", "AUVLAB_CACHE_DIR": str(tmp_path / "cache"),
           "MPLBACKEND": "Agg"}
    out = tmp_path / "f"
    proc = subprocess.run([sys.executable, "-m", "auvlab", "follow", "--duration", "3",
                           "--no-figures", "--out", str(out)], env=env, text=True,
                          capture_output=True, check=False)
    assert proc.returncode == 0, proc.stderr
    notes = [ln for ln in proc.stderr.splitlines() if "using the python engine" in ln]
    assert len(notes) == 1 and "CC=/nonexistent" in notes[0], proc.stderr
    assert (out / "trajectory.csv").exists() and not (out / "follow.png").exists()


@needs_c
def test_the_cache_is_reused_without_recompiling(monkeypatch: pytest.MonkeyPatch,
                                                 tmp_path: Path) -> None:
    _fresh(monkeypatch, tmp_path / "cache")
    calls: list[list[str]] = []
    real_run = subprocess.run

    def counting_run(cmd, *a, **k):  # noqa: ANN001, ANN002, ANN003, ANN202
        calls.append(list(cmd))
        return real_run(cmd, *a, **k)

    monkeypatch.setattr(engine_build.subprocess, "run", counting_run)
    lib = engine.load_library()
    assert len(calls) == 1 and lib.path.is_file()
    assert lib.path.parent.parent == tmp_path / "cache" / "engine"
    assert engine.load_library() is lib  # one handle per process
    assert len(calls) == 1
    monkeypatch.setattr(engine_core, "_LOADED", {})  # a new process: loads, no compile
    again = engine.load_library()
    assert again.path == lib.path and len(calls) == 1
    leftovers = [p for p in lib.path.parent.iterdir() if p != lib.path]
    assert leftovers == []
    sc = Scenario().with_changes(run={"duration": 5.0})
    assert_same_trajectory(simulate(sc), engine.simulate(sc, engine="c"))


@needs_c
def test_changed_sources_or_flags_get_another_key(monkeypatch: pytest.MonkeyPatch) -> None:
    base = engine_build.plan_build((16, 64))
    assert engine_build.plan_build((16, 64)).key == base.key
    assert engine_build.plan_build((32, 64)).key != base.key
    monkeypatch.setattr(engine_build, "FLAGS", (*engine_build.FLAGS, "-DAUVLAB_TEST"))
    assert engine_build.plan_build((16, 64)).key != base.key


@needs_c
def test_concurrent_first_use_builds_once_safely(tmp_path: Path) -> None:
    env = {**os.environ, "AUVLAB_CACHE_DIR": str(tmp_path / "cache")}
    code = ("from auvlab.engine import load_library, simulate_c; "
            "from auvlab.settings.scenario import Scenario; load_library(); "
            "print(len(simulate_c(Scenario().with_changes(run={'duration': 2.0}))))")
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert [o[0].strip() for o in outs] == ["21", "21"]
    files = list((tmp_path / "cache" / "engine").rglob("*"))
    libs = [f for f in files if f.is_file()]
    assert len(libs) == 1 and libs[0].name.startswith("libauvlab_engine"), files
