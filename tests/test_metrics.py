"""Metrics against closed forms on synthetic signals (auvlab.results.metrics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvlab.errors import ParameterError
from auvlab.results.metrics import (
    ERRORS,
    METRIC_UNITS,
    RUDDERS,
    boundary_layer_share,
    case_metrics,
    convergence_time,
    integral_of_square,
    mean_square,
    metric_unit,
    overshoot,
    propulsive_energy,
    reduction_percent,
    rms,
    rudder_activity,
    settling_time,
    signal_statistics,
    window_mask,
)
from auvlab.results.trajectory import SIGNALS, Trajectory

T = 0.1  # the paper's guidance period


def test_rms_and_mean_square_of_a_sine() -> None:
    A, w = 0.3, 2 * math.pi / 5.0
    t = np.arange(0.0, 50.0, 0.01)  # 10 whole periods, endpoint excluded
    x = A * np.sin(w * t)
    assert rms(x) == pytest.approx(A / math.sqrt(2), rel=1e-9)
    assert mean_square(x) == pytest.approx(A * A / 2, rel=1e-9)
    assert rms([3.0, -4.0]) == pytest.approx(math.sqrt(12.5))


def test_integral_of_square_of_sine_over_whole_periods() -> None:
    P = 4.0
    t = np.linspace(0.0, 3 * P, 3001)
    # trapezoid on a periodic integrand over whole periods is exact to round-off
    assert integral_of_square(t, np.sin(2 * math.pi * t / P)) == pytest.approx(3 * P / 2,
                                                                                rel=1e-12)
    assert integral_of_square(t, 2.0 * np.ones_like(t)) == pytest.approx(4.0 * 3 * P)


@pytest.mark.parametrize(("e0", "tau", "band"), [(5.0, 3.0, 0.1), (-2.0, 10.0, 0.05)])
def test_convergence_time_of_exponential(e0: float, tau: float, band: float) -> None:
    t = np.arange(0.0, 200.0, T)
    e = e0 * np.exp(-t / tau)
    assert convergence_time(t, e, band) == pytest.approx(tau * math.log(abs(e0) / band),
                                                         abs=1e-3)


def test_convergence_time_edge_cases() -> None:
    t = np.arange(0.0, 10.0, T)
    assert convergence_time(t, 0.01 * np.ones_like(t), 0.1) == 0.0
    assert convergence_time(t, np.ones_like(t), 0.1) == math.inf
    e = np.ones_like(t)
    e[-1] = 0.0  # only the very last sample inside: converged between the last two
    assert convergence_time(t, e, 0.1) == pytest.approx(t[-2] + 0.9 * T)
    # leaving the band again resets the clock
    e = np.where((t > 3) & (t < 5), 1.0, 0.0)
    assert convergence_time(t, e, 0.5) == pytest.approx(5.0, abs=T)


def test_settling_time_is_relative_band() -> None:
    t = np.arange(0.0, 100.0, T)
    e = 4.0 * np.exp(-t / 2.0)
    assert settling_time(t, e) == pytest.approx(2.0 * math.log(1 / 0.02), abs=1e-3)
    assert settling_time(t, 0 * e, floor=0.1) == 0.0
    with pytest.raises(ParameterError, match="fraction"):
        settling_time(t, e, fraction=1.5)


def test_overshoot_of_damped_cosine() -> None:
    # e = e0 exp(-a t) cos(w t): first opposite-sign extremum where tan(w t) = -a / w,
    # w t* = pi - atan(a / w), value -e0 exp(-a t*) w / sqrt(a^2 + w^2)
    e0, a, w = 2.0, 0.3, 1.2
    t = np.arange(0.0, 60.0, 1e-3)
    e = e0 * np.exp(-a * t) * np.cos(w * t)
    ts = (math.pi - math.atan(a / w)) / w
    ref = e0 * math.exp(-a * ts) * w / math.hypot(a, w)
    assert overshoot(t, e) == pytest.approx(ref, rel=1e-6)
    assert overshoot(t, -e) == pytest.approx(ref, rel=1e-6)


def test_overshoot_zero_without_crossing() -> None:
    t = np.arange(0.0, 20.0, T)
    assert overshoot(t, 3.0 * np.exp(-t)) == 0.0
    assert overshoot(t, np.zeros_like(t)) == 0.0
    e = np.concatenate(([0.0, 0.0], -np.exp(-t[2:])))  # initial sign from first non-zero
    assert overshoot(t, e) == 0.0


def test_reduction_percent() -> None:
    assert reduction_percent(51, 100) == pytest.approx(49.0)
    assert reduction_percent(27.0, 100.0) == pytest.approx(73.0)
    assert reduction_percent(150.0, 100.0) == pytest.approx(-50.0)
    assert math.isnan(reduction_percent(1.0, 0.0))
    assert math.isnan(reduction_percent(math.inf, 1.0))


def test_boundary_layer_share_constructed() -> None:
    y = np.array([0.1, 0.6, 0.2, -0.3, -0.7, 0.0, 0.4, 0.49, 0.5, 2.0])
    z = np.array([0.1, 0.1, 0.9, -0.2, 0.1, -0.6, 0.4, 0.1, 0.1, 0.0])
    s = boundary_layer_share(y, z, 0.5)
    # |y| < 0.5: 0,2,3,5,6,7 (0.5 itself is outside) ; |z| < 0.5: all but 2 and 5
    assert s.y_e == pytest.approx(0.6)
    assert s.z_e == pytest.approx(0.8)
    assert s.both == pytest.approx(0.4)  # 0, 3, 6, 7
    with pytest.raises(ParameterError, match="Delta_L"):
        boundary_layer_share(y, z, 0.0)


def test_energy_proxies() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    assert propulsive_energy(t, 8.0 * np.ones_like(t), 1.0 + 0.0 * t) == pytest.approx(80.0)
    # X_tau = 2 t, u_r = 1: integral t^2 |0..10 = 100; trapezoid exact for linear product
    assert propulsive_energy(t, 2 * t, np.ones_like(t)) == pytest.approx(100.0)
    # delta = A sin(w t) over whole periods: integral (A w cos)^2 = A^2 w^2 L / 2
    A, P = 0.2, 2.0
    w = 2 * math.pi / P
    t = np.arange(0.0, 10.0 + 1e-9, 0.001)
    assert rudder_activity(t, A * np.sin(w * t)) == pytest.approx(A * A * w * w * 5.0,
                                                                  rel=1e-5)
    # piecewise-linear ramp: exact
    assert rudder_activity([0.0, 1.0, 3.0], [0.0, 0.5, 0.5]) == pytest.approx(0.25)


def test_window_validation() -> None:
    t = np.arange(0.0, 10.0, T)
    assert window_mask(t, None).all()
    assert window_mask(t, (5.0, math.inf)).sum() == 50
    for bad in [(5.0, 5.0), (8.0, 2.0), (100.0, 200.0), (math.nan, 3.0), (1.0,)]:
        with pytest.raises(ParameterError, match="window"):
            window_mask(t, bad)  # type: ignore[arg-type]


def test_length_mismatch_rejected() -> None:
    with pytest.raises(ParameterError):
        integral_of_square([0.0, 1.0, 2.0], [1.0, 2.0])
    with pytest.raises(ParameterError, match="band"):
        convergence_time([0.0, 1.0], [1.0, 2.0], -1.0)


# ---------------------------------------------------------------- whole trajectory
def _trajectory() -> tuple[Trajectory, dict[str, float]]:
    """A hand-built run of 100 s at T = 0.1 with known answers."""
    t = np.round(np.arange(0.0, 100.0 + T / 2, T), 10)
    n = t.size
    sig = {name: np.zeros(n) for name in SIGNALS}
    sig["t"] = t
    sig["y_e"] = 4.0 * np.exp(-t / 5.0)  # converges to 0.1 at 5 ln 40
    sig["x_e"] = -3.0 * np.exp(-0.3 * t) * np.cos(1.2 * t)  # damped, overshoots
    sig["z_e"] = np.where(t < 60.0, 0.2, 0.0) + 0.05 * np.sin(2 * math.pi * t / 10.0)
    sig["theta_e"] = np.ones(n)  # never converges
    sig["psi_e"] = np.full(n, 0.01)
    sig["delta_s"] = 0.1 * np.sin(2 * math.pi * t / 4.0)
    sig["delta_r"] = np.full(n, 0.2)
    sig["X_tau"] = np.full(n, 9.0)
    sig["u_r"] = np.full(n, 1.0)
    sig["qp_time"] = np.linspace(0.001, 0.002, n)
    sig["qp_status"] = (np.arange(n) % 100 == 0).astype(float)
    expected = {
        "convergence_time_y_e": 5.0 * math.log(40.0),
        "convergence_time_theta_e": math.inf,
        "convergence_time_psi_e": 0.0,
        "convergence_time_z_e": 60.0,
        "overshoot_y_e": 0.0,
        # transient overshoot is judged before the window (20 s): z_e is still >= 0.15
        # there; its dip to -0.05 after 60 s is late ripple, not overshoot
        "overshoot_z_e": 0.0,
        "rms_psi_e": 0.01,
        "ms_delta_s": 0.005,  # over [20, 100]: 20 whole periods
        "is_delta_s": 0.005 * 80.0,
        # A^2 w^2 L / 2 with the finite-difference factor sinc^2(w T / 2) (exact here)
        "rudder_activity_delta_s": 2 * 0.01 * math.sin(math.pi / 40) ** 2 * 800 / T,
        "var_delta_s": 0.005,
        "var_delta_r": 0.0,
        "ms_delta_r": 0.04,
        "is_delta_r": 0.04 * 80.0,
        "rudder_activity_delta_r": 0.0,
        "propulsive_energy": 9.0 * 80.0,
        "qp_failures": 11.0,
        "mpc_step_median_ms": 1.5,
        "final_time": 100.0,
        "window_start": 20.0,
        "window_end": 100.0,
        "rms_window_psi_e": 0.01,
        "max_abs_window_theta_e": 1.0,
    }
    return Trajectory(sig), expected


def test_case_metrics_on_hand_built_trajectory() -> None:
    traj, expected = _trajectory()
    m = case_metrics(traj, window=(20.0, math.inf), band=0.1, Delta_L=0.5)
    assert all(isinstance(v, float) for v in m.values())
    for key, ref in expected.items():
        if math.isinf(ref):
            assert m[key] == ref, key
        else:
            assert m[key] == pytest.approx(ref, rel=2e-3, abs=1e-9), key
    assert math.isnan(m["rms_theta_e"])  # never converged: undefined
    # z_e: after 60 s it is a 0.05 sine (whole periods to 100 s)
    assert m["rms_z_e"] == pytest.approx(0.05 / math.sqrt(2), rel=0.02)
    e0, a, w = 3.0, 0.3, 1.2
    ts = (math.pi - math.atan(a / w)) / w
    assert m["overshoot_x_e"] == pytest.approx(e0 * math.exp(-a * ts) * w / math.hypot(a, w),
                                               rel=0.01)
    # boundary layer over [20, 100]: y_e inside throughout, z_e (<= 0.25) inside,
    # x_e and the rest do not enter the share
    assert m["boundary_layer_share"] == 1.0
    assert m["mpc_step_p95_ms"] == pytest.approx(1.95, rel=1e-3)
    # without a window the whole run is the transient: the dip counts
    assert case_metrics(traj, None)["overshoot_z_e"] == pytest.approx(0.05, rel=2e-3)


def test_convergence_just_before_the_end_is_not_convergence() -> None:
    traj, _ = _trajectory()
    sig = dict(traj.signals)
    sig["y_e"] = np.where(sig["t"] < 97.0, 1.0, 0.0)  # enters the band 3 s before the end
    m = case_metrics(Trajectory(sig), (20.0, math.inf), band=0.1)
    assert m["convergence_time_y_e"] == math.inf and math.isnan(m["rms_y_e"])
    m = case_metrics(Trajectory(sig), (20.0, math.inf), band=0.1, min_dwell=2.0)
    assert m["convergence_time_y_e"] == pytest.approx(96.9 + 0.1 * 0.9 / 1.0, abs=1e-9)


def test_case_metrics_names_are_stable() -> None:
    traj, _ = _trajectory()
    m = case_metrics(traj, None)
    names = set()
    for e in ERRORS:
        names |= {f"convergence_time_{e}", f"overshoot_{e}", f"rms_{e}", f"rms_window_{e}",
                  f"max_abs_window_{e}"}
    for d in RUDDERS:
        names |= {f"ms_{d}", f"var_{d}", f"is_{d}", f"rudder_activity_{d}"}
    names |= {"boundary_layer_share", "boundary_layer_share_y_e", "boundary_layer_share_z_e",
              "propulsive_energy", "qp_failures", "mpc_step_median_ms", "mpc_step_p95_ms",
              "final_time", "window_start", "window_end"}
    assert set(m) == names
    assert m["window_start"] == 0.0
    assert m["boundary_layer_share_y_e"] == pytest.approx(
        np.mean(np.abs(traj["y_e"]) < 0.5))


def test_case_metrics_window_and_bands_validated() -> None:
    traj, _ = _trajectory()
    with pytest.raises(ParameterError, match="band"):
        case_metrics(traj, None, band=0.0)
    with pytest.raises(ParameterError, match="Delta_L"):
        case_metrics(traj, None, Delta_L=-1.0)
    with pytest.raises(ParameterError, match="window"):
        case_metrics(traj, (50.0, 10.0))
    m = case_metrics(traj, None, angle_band=2.0)
    assert m["convergence_time_theta_e"] == 0.0
    assert m["convergence_time_y_e"] == pytest.approx(5.0 * math.log(40.0), rel=1e-3)


def test_every_metric_has_its_unit_in_one_table() -> None:
    traj, _ = _trajectory()
    names = set(case_metrics(traj, None)) | set(signal_statistics(traj, None))
    assert names <= set(METRIC_UNITS)
    expected = {"convergence_time_psi_e": "s", "overshoot_y_e": "m", "overshoot_theta_e": "rad",
                "rms_window_z_e": "m", "max_abs_window_psi_e": "rad", "ms_delta_s": "rad^2",
                "var_delta_r": "rad^2", "is_delta_r": "rad^2 s",
                "rudder_activity_delta_s": "rad^2/s", "boundary_layer_share": "",
                "propulsive_energy": "J", "qp_failures": "", "mpc_step_p95_ms": "ms",
                "final_time": "s", "median_window_u_F": "m/s", "max_abs_psi_ed": "rad"}
    assert {k: metric_unit(k) for k in expected} == expected
    assert metric_unit("is_delta_s_whole_run") == "rad^2 s"
    with pytest.raises(ParameterError, match="rms_speed"):
        metric_unit("rms_speed")


def test_signal_statistics_of_a_hand_built_run() -> None:
    traj, _ = _trajectory()
    sig = dict(traj.signals)
    t = sig["t"]
    sig["k_theta"] = np.where(t == 30.0, 0.25, -1.0)  # one positive sample, outside no window
    sig["k_psi"] = np.full(t.size, -0.5)
    sig["theta_ed"] = -0.7 * np.cos(t)  # |.| peaks at 0.7 (t = 0)
    sig["psi_ed"] = np.where(t > 90.0, -1.5, 0.1)
    sig["u_r"] = np.where(t < 20.0, 0.0, 1.0 + 0.002 * (t - 60.0))  # median at t = 60
    sig["u_F"] = 0.5 + t / 100.0  # median over [20, 100] = 0.5 + 0.6
    sig["v_r"] = np.where(t < 20.0, 3.0, 0.02 * np.sin(t))
    sig["w_r"] = np.where(t == 50.0, -0.04, 0.0)
    s = signal_statistics(Trajectory(sig), (20.0, math.inf))
    assert s["max_stability_condition"] == 0.25
    assert s["max_abs_theta_ed"] == pytest.approx(0.7)
    assert s["max_abs_psi_ed"] == 1.5
    assert s["median_window_u_F"] == pytest.approx(1.1)
    assert s["median_window_u_r"] == pytest.approx(1.0, abs=1e-12)
    assert s["max_abs_window_v_r"] == pytest.approx(0.02, rel=1e-3)  # the 3.0 is before 20 s
    assert s["max_abs_window_w_r"] == 0.04
    sig["k_psi"] = np.where(t == 40.0, np.nan, -0.5)
    assert math.isnan(signal_statistics(Trajectory(sig), None)["max_stability_condition"])
