"""The closed loop end to end: convergence, determinism, QP failures mid-run, CSV, the
default path's clearance, and the paper cases."""

import math

import numpy as np
import pytest

import auvlab.model.guidance.mpc as mpc_module
from auvlab.model.loop import ClosedLoop, nearest_parameter, simulate
from auvlab.model.path import NaturalCubicSpline
from auvlab.results.trajectory import SIGNALS, Trajectory
from auvlab.settings.scenario import DEFAULT_WAYPOINTS, Scenario
from auvlab.studies.experiments import PAPER_CASES, paper_scenario

SHORT = {"duration": 40.0}


def _seabed_depth(xi, eta):
    """Eq. (58) with the paper's 12 hills, written out independently of auvlab.planning."""
    xo = np.array([20, 50, 80, 10, 40, 70, 30, 60, 90, 20, 50, 80.0])
    yo = -np.array([80, 80, 80, 60, 60, 60, 40, 40, 40, 20, 20, 20.0])
    H = np.array([11, 4, 11, 8, 14, 4, 4, 11, 8, 11, 8, 11.0])
    k = 0.01 * np.array([1, 5, 1, 5, 2, 5, 5, 1, 5, 1, 5, 1.0])
    return 10 - np.sum(H * np.exp(-k * (xi[:, None] - xo) ** 2 - k * (eta[:, None] - yo) ** 2),
                       axis=1)


def test_default_path_clears_the_seabed_and_the_turning_limit():
    path = NaturalCubicSpline(DEFAULT_WAYPOINTS)
    sig = np.linspace(0, path.sigma_end, 5001)
    p = path.position(sig)
    clearance = _seabed_depth(p[:, 0], p[:, 1]) - p[:, 2]
    assert clearance.min() > 0.5
    assert path.curvature(sig).max() < 0.1


def test_target_starts_at_the_nearest_path_point():
    path = NaturalCubicSpline([(0, 0, 5), (50, 0, 5), (100, 0, 5)])
    assert nearest_parameter(path, (30.0, 4.0, 5.0)) == pytest.approx(0.6, abs=1e-6)
    assert nearest_parameter(path, (-20.0, 0.0, 5.0)) == 0.0


def test_initial_state_follows_the_paper_and_zeroes_the_observer():
    loop = ClosedLoop(Scenario())
    x = loop.initial_state()
    assert x[:5] == [0.0, 0.0, 3.0, 0.0, -math.pi / 2]
    assert x[5] == 1.0  # u_r(0) = u_rd
    x_e = loop.errors(x)[0]
    assert x[11] + 1.1 * x_e == pytest.approx(0.0)  # d_hat_x(0) = d_xp + k_xp x_e = 0


@pytest.mark.parametrize("case", ["still_mpc", "still_los1"])
def test_still_water_cases_converge_and_follow_the_path_to_its_end(case):
    tr = simulate(paper_scenario(case))
    assert tr.meta["reached_path_end"] and tr.meta["stop_reason"] == "path end"
    late = tr.window(80.0)
    assert np.max(np.abs(late["y_e"])) < 0.15 and np.max(np.abs(late["z_e"])) < 0.05
    assert np.max(np.abs(late["x_e"])) < 0.01
    assert np.median(late["u_F"]) == pytest.approx(1.0, abs=0.01)
    for name in SIGNALS:
        assert np.all(np.isfinite(tr[name])), name
    # the fins never leave their limits, the propeller never reverses
    assert np.max(np.abs(tr["delta_s"])) <= np.radians(20) + 1e-12
    assert np.min(tr["X_tau"]) >= 0.0


def test_mpc_commands_keep_the_stability_condition_and_bounds():
    tr = simulate(paper_scenario("wave_mpc").with_changes(run=SHORT))
    assert np.max(tr["k_theta"]) <= 0.0 and np.max(tr["k_psi"]) <= 0.0
    assert np.max(np.abs(tr["theta_ed"])) <= math.pi / 4 + 1e-12
    assert np.max(np.abs(tr["psi_ed"])) <= math.pi / 2 + 1e-12


def test_same_scenario_gives_the_same_numbers():
    sc = paper_scenario("wave_los1").with_changes(
        run=SHORT, waves={"kind": "irregular", "seed": 3})
    a, b = simulate(sc), simulate(sc)
    for name in SIGNALS:
        if name != "qp_time":
            assert np.array_equal(a[name], b[name]), name
    c = simulate(sc.with_changes(waves={"seed": 4}))
    assert not np.array_equal(a["u_w"], c["u_w"])


def test_a_qp_failure_mid_run_is_held_logged_and_counted(monkeypatch, caplog):
    real = mpc_module.solve_box_qp
    calls = {"n": 0}

    def flaky(*args, **kwargs):
        calls["n"] += 1
        if 100 <= calls["n"] < 120:  # steps 100..119 fail
            raise FloatingPointError("injected")
        return real(*args, **kwargs)

    monkeypatch.setattr(mpc_module, "solve_box_qp", flaky)
    tr = simulate(paper_scenario("still_mpc").with_changes(run=SHORT))
    failed = tr["qp_status"] == 1.0
    assert tr.meta["qp_failures"] == int(failed.sum()) == 20
    idx = np.flatnonzero(failed)
    # the command before the first failure is held through the failures
    held = tr["theta_ed"][idx[0] - 1], tr["psi_ed"][idx[0] - 1]
    assert np.all(tr["theta_ed"][idx] == held[0]) and np.all(tr["psi_ed"][idx] == held[1])
    assert all(np.isfinite(tr[name]).all() for name in SIGNALS)
    assert any("fail" in r.message.lower() for r in caplog.records)


def test_trajectory_csv_round_trip_is_exact(tmp_path):
    tr = simulate(paper_scenario("still_los2").with_changes(run={"duration": 5.0}))
    path = tr.to_csv(tmp_path / "t.csv")
    back = Trajectory.from_csv(path)
    assert back.names == SIGNALS
    for name in SIGNALS:
        assert np.array_equal(back[name], tr[name])
    assert not list(tmp_path.glob(".*tmp"))  # no temporary left behind


def test_paper_cases_differ_only_where_the_paper_says():
    cases = {c: paper_scenario(c) for c in PAPER_CASES}
    assert cases["still_los1"].guidance.los.lookahead == 5.0
    assert cases["wave_los2"].guidance.los.lookahead == 15.0
    assert cases["wave_mpc"].guidance.mpc.Delta_L == 0.5
    assert cases["still_mpc"].guidance.mpc.Delta_L == 0.0
    assert cases["wave_mpc"].waves.kind == "regular" and cases["still_mpc"].waves.kind == "none"
    assert len({c.gains for c in cases.values()}) == 1


def test_wave_cases_keep_a_base_sea_and_still_cases_have_none():
    base = Scenario().with_changes(waves={"kind": "irregular", "seed": 9, "height": 0.7})
    assert paper_scenario("wave_mpc", base=base).waves == base.waves
    assert paper_scenario("still_los1", base=base).waves.kind == "none"
    assert paper_scenario("wave_los1").waves.kind == "regular"


def test_a_malformed_csv_cell_is_named_by_row_and_column(tmp_path):
    from auvlab.errors import ParameterError

    f = tmp_path / "bad.csv"
    f.write_text("t,y_e\n0.0,1.0\n0.1,oops\n")
    with pytest.raises(ParameterError) as info:
        Trajectory.from_csv(f)
    assert "bad.csv:3 column y_e" in info.value.field and info.value.value == "oops"
    f.write_text("t,y_e\n0.0\n")
    with pytest.raises(ParameterError, match="2 cells"):
        Trajectory.from_csv(f)
