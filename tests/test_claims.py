"""The claims table and its judge: synthetic metrics just above and just below thresholds
worked out by hand from the paper's statements (so a wrong comparison sign fails)."""

import math

import pytest

from auvlab.errors import ParameterError
from auvlab.studies.claims import (
    CLAIMS,
    Claim,
    Condition,
    judge,
    measurement_unit,
    measurements,
)

STILL = ("still_mpc", "still_los1", "still_los2")
CASES = (*STILL, "wave_los1", "wave_los2", "wave_mpc")


def good():
    """Metrics of six cases that satisfy every claim with a margin."""
    conv = {"still_mpc": 10.0, "still_los1": 16.0, "still_los2": 49.0,
            "wave_los1": 13.0, "wave_los2": 35.0, "wave_mpc": 41.0}
    over = {"still_mpc": 0.01, "still_los1": 0.03, "still_los2": 0.0}
    metrics = {c: {"convergence_time_y_e": conv[c] - 1.0, "convergence_time_z_e": conv[c],
                   "overshoot_y_e": over.get(c, 0.2), "overshoot_z_e": 0.0,
                   "max_abs_window_y_e": 0.05, "max_abs_window_z_e": 0.02,
                   "convergence_band": 0.1 if c in STILL else 0.5,
                   "boundary_layer_share": 1.0} for c in CASES}
    statistics = {c: {"max_stability_condition": -0.0, "max_abs_theta_ed": 0.2,
                      "max_abs_psi_ed": 0.4, "median_window_u_r": 1.0,
                      "median_window_u_F": 1.0, "max_abs_window_v_r": 0.01,
                      "max_abs_window_w_r": 0.002} for c in CASES}
    red = {"ms_delta_s": 49.0, "ms_delta_r": 46.0, "is_delta_s_whole_run": 73.0,
           "is_delta_r_whole_run": 71.0}
    reductions = {"wave_los1": dict(red), "wave_los2": dict(red)}
    timing = {"daqp": {"median_ms": 0.01}, "cvxpy": {"median_ms": math.nan}}
    return {"metrics": metrics, "statistics": statistics, "reductions": reductions,
            "timing": timing}


def verdicts(data, window=(60.0, 146.0)):
    values = measurements(data["metrics"], data["statistics"], data["reductions"],
                          data["timing"], window)
    return {v.id: v.verdict for v in judge(values)}


def with_change(path, value):
    data = good()  # a fresh copy on every call
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


def test_the_synthetic_run_reproduces_every_claim():
    assert set(verdicts(good()).values()) == {"yes"}
    assert len(CLAIMS) == 14 and len({c.id for c in CLAIMS}) == 14


@pytest.mark.parametrize("path,value,claim,verdict", [
    # Sec. 5.2: still-water errors within 0.1 m after the window start, and converged
    (("metrics", "still_los2", "max_abs_window_y_e"), 0.0999, "still_errors_converge", "yes"),
    (("metrics", "still_los2", "max_abs_window_y_e"), 0.1001, "still_errors_converge", "no"),
    (("metrics", "still_mpc", "convergence_time_z_e"), math.inf, "still_errors_converge", "no"),
    # LOS-1 overshoots more than LOS-2 (strictly)
    (("metrics", "still_los2", "overshoot_y_e"), 0.0299, "los1_overshoots", "yes"),
    (("metrics", "still_los2", "overshoot_y_e"), 0.03, "los1_overshoots", "no"),
    (("metrics", "still_los2", "overshoot_y_e"), 0.0301, "los1_overshoots", "no"),
    # LOS-2 (49 s; z_e is the later of the two errors) converges later than LOS-1
    (("metrics", "still_los1", "convergence_time_z_e"), 48.99, "los2_converges_slowly", "yes"),
    (("metrics", "still_los1", "convergence_time_z_e"), 49.0, "los2_converges_slowly", "no"),
    (("metrics", "still_los1", "convergence_time_z_e"), 49.01, "los2_converges_slowly", "no"),
    # MPC converges before both LOS (16 s and 49 s)
    (("metrics", "still_mpc", "convergence_time_z_e"), 15.99, "mpc_converges_first", "yes"),
    (("metrics", "still_mpc", "convergence_time_z_e"), 16.01, "mpc_converges_first", "no"),
    (("metrics", "still_mpc", "convergence_time_y_e"), 30.0, "mpc_converges_first", "no"),
    # no overshoot, judged as < 0.05 m
    (("metrics", "still_mpc", "overshoot_z_e"), 0.0499, "mpc_no_overshoot", "yes"),
    (("metrics", "still_mpc", "overshoot_z_e"), 0.05, "mpc_no_overshoot", "no"),
    (("metrics", "still_mpc", "overshoot_z_e"), 0.0501, "mpc_no_overshoot", "no"),
    # stability condition (40) k <= 0, bounds (36) |theta_ed| <= pi/4, |psi_ed| <= pi/2
    (("statistics", "wave_mpc", "max_stability_condition"), 1e-6, "mpc_commands_bounded", "no"),
    (("statistics", "wave_mpc", "max_stability_condition"), -1e-6, "mpc_commands_bounded",
     "yes"),
    (("statistics", "still_mpc", "max_abs_theta_ed"), 0.785398, "mpc_commands_bounded", "yes"),
    (("statistics", "still_mpc", "max_abs_theta_ed"), 0.785399, "mpc_commands_bounded", "no"),
    (("statistics", "wave_mpc", "max_abs_psi_ed"), 1.570796, "mpc_commands_bounded", "yes"),
    (("statistics", "wave_mpc", "max_abs_psi_ed"), 1.570797, "mpc_commands_bounded", "no"),
    (("statistics", "still_los1", "max_abs_psi_ed"), 3.0, "mpc_commands_bounded", "yes"),
    # u_r within 0.01 m/s and u_F within 0.02 m/s of u_rd = 1
    (("statistics", "still_los1", "median_window_u_r"), 1.0099, "speeds_converge", "yes"),
    (("statistics", "still_los1", "median_window_u_r"), 1.0101, "speeds_converge", "no"),
    (("statistics", "still_los1", "median_window_u_r"), 0.9899, "speeds_converge", "no"),
    (("statistics", "still_los2", "median_window_u_F"), 0.9801, "speeds_converge", "yes"),
    (("statistics", "still_los2", "median_window_u_F"), 0.9799, "speeds_converge", "no"),
    (("statistics", "wave_los1", "median_window_u_r"), 0.5, "speeds_converge", "yes"),
    # sway and heave below 0.05 m/s in still water
    (("statistics", "still_los2", "max_abs_window_w_r"), 0.0499, "sway_heave_small", "yes"),
    (("statistics", "still_los2", "max_abs_window_w_r"), 0.0501, "sway_heave_small", "no"),
    (("statistics", "wave_los2", "max_abs_window_w_r"), 0.3, "sway_heave_small", "yes"),
    # Sec. 5.3: more than 95 % of the window inside the boundary layer
    (("metrics", "wave_mpc", "boundary_layer_share"), 0.951, "waves_within_boundary_layer",
     "yes"),
    (("metrics", "wave_mpc", "boundary_layer_share"), 0.95, "waves_within_boundary_layer",
     "no"),
    # Sec. 6: the MPC step under 10 ms (the slower of the timed back ends)
    (("timing", "daqp", "median_ms"), 9.99, "mpc_step_under_10ms", "yes"),
    (("timing", "daqp", "median_ms"), 10.01, "mpc_step_under_10ms", "no"),
    (("timing", "cvxpy", "median_ms"), 12.0, "mpc_step_under_10ms", "no"),
    (("timing", "cvxpy", "median_ms"), 0.5, "mpc_step_under_10ms", "yes"),
    (("timing", "daqp", "median_ms"), math.nan, "mpc_step_under_10ms", "no"),
])
def test_a_claim_flips_at_its_threshold(path, value, claim, verdict):
    assert verdicts(with_change(path, value))[claim] == verdict


@pytest.mark.parametrize("los1,los2,verdict", [
    (49.0, 49.0, "yes"),
    (64.0, 34.0, "yes"),  # 49 +- 15 percentage points, inclusive
    (64.01, 50.0, "yes (vs LOS-2 only)"),
    (50.0, 33.99, "yes (vs LOS-1 only)"),
    (math.nan, 50.0, "yes (vs LOS-2 only)"),
    (90.0, 0.3, "direction only"),  # the paper's sign, the number off
    (90.0, -0.1, "no"),
    (-49.0, -49.0, "no"),
    (math.nan, math.nan, "no"),
])
def test_rudder_reductions_against_the_papers_49_percent(los1, los2, verdict):
    data = good()
    data["reductions"]["wave_los1"]["ms_delta_s"] = los1
    data["reductions"]["wave_los2"]["ms_delta_s"] = los2
    got = verdicts(data)
    assert got["ms_delta_s_reduction"] == verdict
    assert got["ms_delta_r_reduction"] == "yes"  # the others untouched


def test_integral_of_square_claims_read_the_whole_run_reductions():
    data = good()
    data["reductions"]["wave_los1"]["is_delta_r_whole_run"] = 71.0 - 15.01
    data["reductions"]["wave_los2"]["is_delta_r_whole_run"] = 71.0 + 15.0
    assert verdicts(data)["is_delta_r_reduction"] == "yes (vs LOS-2 only)"


def test_measurements_aggregate_as_documented():
    data = good()
    data["statistics"]["still_los1"]["median_window_u_F"] = 0.97
    data["statistics"]["still_mpc"]["max_abs_window_v_r"] = 0.04
    data["statistics"]["wave_mpc"]["max_abs_psi_ed"] = 1.2
    data["timing"]["cvxpy"]["median_ms"] = 0.7
    v = measurements(data["metrics"], data["statistics"], data["reductions"], data["timing"],
                     (60.0, 146.0), u_rd=1.0)
    assert v["still_los2.convergence_time_position"] == 49.0  # max(48, 49)
    assert v["still_los1.overshoot_position"] == 0.03
    assert v["still_los1.speed_error_u_F"] == pytest.approx(0.03, abs=1e-15)
    assert v["still.max_abs_window_v_r_w_r"] == 0.04
    assert v["mpc.max_abs_psi_ed"] == 1.2
    assert v["timing.step_ms"] == 0.7 and v["window.start"] == 60.0
    assert v["reduction.wave_los2.ms_delta_r"] == 46.0
    # a NaN in a group makes the worst value NaN, whatever the order
    data["statistics"]["still_mpc"]["max_abs_window_w_r"] = math.nan
    v = measurements(data["metrics"], data["statistics"], data["reductions"], data["timing"],
                     (60.0, 146.0))
    assert math.isnan(v["still.max_abs_window_v_r_w_r"])
    assert verdicts(data)["sway_heave_small"] == "no"


def test_speeds_are_judged_against_the_scenarios_u_rd():
    data = good()
    for c in STILL:
        data["statistics"][c]["median_window_u_r"] = 1.5
        data["statistics"][c]["median_window_u_F"] = 1.49
    v = measurements(data["metrics"], data["statistics"], data["reductions"], data["timing"],
                     (60.0, 146.0), u_rd=1.5)
    assert {x.id: x.verdict for x in judge(v)}["speeds_converge"] == "yes"
    assert verdicts(data)["speeds_converge"] == "no"  # against u_rd = 1


def test_every_name_of_the_table_is_a_measurement_with_a_unit():
    v = measurements(**{k: good()[k] for k in ("metrics", "statistics", "reductions",
                                               "timing")}, window=(60.0, 146.0))
    for claim in CLAIMS:
        for name in claim.names():
            assert name in v, (claim.id, name)
            assert isinstance(measurement_unit(name), str)
    assert measurement_unit("still_mpc.overshoot_position") == "m"
    assert measurement_unit("reduction.wave_los1.ms_delta_s") == "%"
    assert measurement_unit("wave_mpc.convergence_time_y_e") == "s"
    assert measurement_unit("still_los1.ms_delta_r_whole_run") == "rad^2"


def test_texts_are_filled_and_the_comparisons_recorded():
    values = measurements(**{k: good()[k] for k in ("metrics", "statistics", "reductions",
                                                    "timing")}, window=(60.0, 146.0))
    out = {v.id: v for v in judge(values)}
    assert out["mpc_no_overshoot"].measured == ("MPC overshoot 0.010 m (worst of y_e, z_e, "
                                                "before 60 s)")
    assert out["mpc_no_overshoot"].judged_on == ["still_mpc.overshoot_position < 0.05"]
    assert out["ms_delta_s_reduction"].statement.endswith("(window from 60 s)")
    assert out["ms_delta_s_reduction"].measured == ("49.0 % lower than LOS-1, 49.0 % lower "
                                                    "than LOS-2")
    assert out["mpc_step_under_10ms"].measured.endswith("cvxpy not timed")
    # step times keep 3 significant digits, however short (the C engine's are < 1 us)
    fast = {**values, "timing.runs_median_ms": 0.000243}
    step = {v.id: v for v in judge(fast)}["mpc_step_under_10ms"].measured
    assert step.startswith("median step in the runs 0.000243 ms;")
    assert out["mpc_no_overshoot"].values == {"still_mpc.overshoot_position": 0.01}


def test_a_missing_measurement_is_named():
    with pytest.raises(ParameterError, match="still_mpc.overshoot_position"):
        judge({"window.start": 60.0}, [c for c in CLAIMS if c.id == "mpc_no_overshoot"])


def test_malformed_claims_are_refused():
    with pytest.raises(ParameterError, match="op"):
        Condition("a", "=<", 1.0)
    with pytest.raises(ParameterError, match="conditions"):
        Claim("x", "1", "s", "p", "m")
    with pytest.raises(ParameterError, match="paper_value"):
        Claim("x", "1", "s", "p", "m", rule="paper number")
    with pytest.raises(ParameterError, match="rule"):
        Claim("x", "1", "s", "p", "m", rule="most")
