"""The cascade of Fig. 1, closed and integrated: plant, waves, virtual target, guidance,
ADSMC.

Time base. The guidance law (MPC or LOS) runs at the paper's T = 0.1 s on the errors
measured at t_k and its command (theta_ed, psi_ed) is held over [t_k, t_k + T). Everything
else — vehicle (15)-(18), virtual target (26), (29), (30), the ADSMC actuator and
adaptive states (44)-(55) — is one continuous-time system, integrated by classical RK4
with ``run.substeps`` steps per T (default 10, dt = 0.01 s). The continuous state is

    x = [xi, eta, zeta, theta, psi, u_r, v_r, w_r, q, r,        vehicle
         sigma, d_xp,                                          virtual target, observer
         X_tau, delta_s, delta_r,                              integrated actuators
         d_hat_u, d_hat_q, d_hat_r]                            adaptive estimates

After each RK4 step the actuator states are clipped to their limits; inside a step their
rates are zeroed at a limit when they push outward (anti-windup), and adaptation is
frozen while its actuator is held there.

The C FMU (``auvlab fmu``) mirrors this module operation for operation.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

import numpy as np

from auvlab.errors import ParameterError
from auvlab.model.control.adsmc import pitch_law, saturated_rate, surge_law, yaw_law
from auvlab.model.envelope import Divergence, error_violation, state_violation
from auvlab.model.frenet import frame_rates, frenet_errors
from auvlab.model.guidance.command import GuidanceCommand, GuidanceLaw
from auvlab.model.guidance.los import LOSGuidance
from auvlab.model.path import NaturalCubicSpline
from auvlab.model.vehicle import (
    NominalModel,
    kinematics,
    make_plant,
    propeller_speed,
)
from auvlab.model.virtual_target import (
    initial_observer_state,
    observer_estimate,
    observer_rate,
    parameter_rate,
    target_speed,
)
from auvlab.model.waves import WaveField
from auvlab.results.trajectory import SIGNALS, Trajectory
from auvlab.settings.scenario import Scenario

log = logging.getLogger(__name__)

STATE_NAMES: tuple[str, ...] = (
    "xi", "eta", "zeta", "theta", "psi", "u_r", "v_r", "w_r", "q", "r",
    "sigma", "d_xp", "X_tau", "delta_s", "delta_r", "d_hat_u", "d_hat_q", "d_hat_r",
)
I_SIGMA, I_DXP, I_XTAU, I_DS, I_DR = 10, 11, 12, 13, 14


def make_guidance(scenario: Scenario) -> GuidanceLaw:
    """The guidance law of ``scenario.guidance`` (MPC or LOS)."""
    g = scenario.guidance
    if g.law == "los":
        return LOSGuidance(g.los)
    from auvlab.model.guidance.mpc import MPCGuidance  # cvxpy is only imported when needed

    return MPCGuidance(g.mpc, scenario.run.u_rd, scenario.run.guidance_period)


def nearest_parameter(path: NaturalCubicSpline, point: tuple[float, float, float],
                      samples_per_segment: int = 200) -> float:
    """sigma of the path point nearest ``point`` (dense search, then a Newton polish)."""
    sig = np.linspace(0.0, path.sigma_end, path.n_segments * samples_per_segment + 1)
    d = np.linalg.norm(path.position(sig) - np.asarray(point), axis=1)
    s = float(sig[int(np.argmin(d))])
    for _ in range(5):  # minimise |p(s) - point|^2
        p, d1, d2 = (path.derivative(s, k) for k in (0, 1, 2))
        diff = p - np.asarray(point)
        g, h = float(diff @ d1), float(d1 @ d1 + diff @ d2)
        if h <= 0:
            break
        s = min(max(s - g / h, 0.0), path.sigma_end)
    return s


class ClosedLoop:
    """One scenario's closed loop: builds the parts once, then evaluates the state
    derivative ([`derivative()`][auvlab.model.loop.ClosedLoop.derivative]) and the guidance step
    ([`guidance_step()`][auvlab.model.loop.ClosedLoop.guidance_step])."""

    def __init__(self, scenario: Scenario, path: NaturalCubicSpline | None = None) -> None:
        self.scenario = scenario
        self.path = path if path is not None else NaturalCubicSpline(scenario.path.waypoints)
        self.model = NominalModel.from_vehicle(scenario.vehicle, scenario.run.u_rd)
        self.plant = make_plant(scenario.vehicle, scenario.plant, scenario.run.u_rd)
        self.waves = WaveField.from_settings(scenario.waves)
        self.guidance = make_guidance(scenario)
        v = scenario.vehicle
        self.fin_limit = v.fin_limit
        self.thrust_limit = v.max_thrust

    # ------------------------------------------------------------------ initial state
    def initial_state(self) -> list[float]:
        """x(0): the paper's pose, u_r(0) = u_rd unless given, the target at the path
        point nearest the vehicle, d_hat_x(0) = 0, trim thrust, fins centred."""
        sc = self.scenario
        ini = sc.initial
        u0 = sc.run.u_rd if ini.surge is None else ini.surge
        pose = ini.pose()
        sigma0 = nearest_parameter(self.path, pose[:3])
        target = self.path.point(sigma0)
        err = frenet_errors(pose[:3], pose[3], pose[4], target)
        d_xp0 = initial_observer_state(err.x_e, sc.gains.k_xp)
        X0 = min(max(self.model.trim_thrust(u0), 0.0), self.thrust_limit)
        return [*pose, u0, ini.sway, ini.heave, ini.pitch_rate, ini.yaw_rate,
                sigma0, d_xp0, X0, 0.0, 0.0, 0.0, 0.0, 0.0]

    # ------------------------------------------------------------------ guidance
    def errors(self, x: list[float]) -> tuple[float, float, float, float, float]:
        e = frenet_errors((x[0], x[1], x[2]), x[3], x[4], self.path.point(x[I_SIGMA]))
        return e.x_e, e.y_e, e.z_e, e.theta_e, e.psi_e

    def guidance_step(self, x: list[float]) -> GuidanceCommand:
        """The guidance law on the errors at a sample instant."""
        _, y_e, z_e, theta_e, psi_e = self.errors(x)
        return self.guidance.command(y_e, z_e, theta_e, psi_e)

    # ------------------------------------------------------------------ dynamics
    def derivative(self, t: float, x: list[float], theta_ed: float, psi_ed: float,
                   record: dict[str, float] | None = None) -> list[float]:
        """x' of the continuous part of the loop under a held guidance command.

        With ``record`` given, every signal of
        [`auvlab.results.trajectory.SIGNALS`][auvlab.results.trajectory.SIGNALS] that is a
        function of (t, x, command) is written into it.
        """
        sc = self.scenario
        gains = sc.gains
        model = self.model
        u_rd = sc.run.u_rd
        (xi, eta, zeta, theta, psi, u, v, w, q, r, sigma, d_xp,
         X_tau, delta_s, delta_r, d_hat_u, d_hat_q, d_hat_r) = x
        n_seg = self.path.n_segments

        # virtual target and errors (20), observer (26), speed law (29), update (30)
        target = self.path.point(sigma)
        e = frenet_errors((xi, eta, zeta), theta, psi, target)
        along = u * math.cos(e.psi_e) * math.cos(e.theta_e)
        d_hat_x = observer_estimate(d_xp, e.x_e, gains.k_xp)
        u_F = target_speed(e.x_e, along, d_hat_x, gains)
        at_end = sigma >= n_seg
        if at_end:
            u_F = 0.0
        sigma_dot = parameter_rate(u_F, target.speed)
        d_xp_dot = observer_rate(d_xp, e.x_e, along, u_F, gains.k_xp)
        q_F, r_F = frame_rates(target, sigma_dot)

        # plant: waves act on the kinematics (15), hydrodynamics see relative velocity
        wave = self.waves.velocity(t, xi, eta, zeta)
        eta_dot = kinematics(theta, psi, u, v, w, q, r, wave)
        u_dot, v_dot, w_dot, q_dot, r_dot = self.plant.accelerations(
            u, v, w, q, r, theta, X_tau, delta_s, delta_r)

        # ADSMC (44)-(55) with measured accelerations
        surge = surge_law(u, u_dot, X_tau, d_hat_u, u_rd, model, gains)
        pitch = pitch_law(theta, e.theta_e, theta_ed, q, q_dot, q_F, delta_s, d_hat_q, u,
                          u_dot, model, gains)
        yaw = yaw_law(theta, q, e.psi_e, psi_ed, r, r_dot, q_dot, target.theta_F, q_F, r_F,
                      delta_r, d_hat_r, u, u_dot, model, gains)
        lim, xlim = self.fin_limit, self.thrust_limit
        X_rate = saturated_rate(X_tau, surge.actuator_rate, 0.0, xlim)
        ds_rate = saturated_rate(delta_s, pitch.actuator_rate, -lim, lim)
        dr_rate = saturated_rate(delta_r, yaw.actuator_rate, -lim, lim)
        du_rate = surge.estimate_rate if X_rate == surge.actuator_rate else 0.0
        dq_rate = pitch.estimate_rate if ds_rate == pitch.actuator_rate else 0.0
        dr_est_rate = yaw.estimate_rate if dr_rate == yaw.actuator_rate else 0.0

        if record is not None:
            record.update(
                t=t, xi=xi, eta=eta, zeta=zeta, theta=theta, psi=psi, u_r=u, v_r=v, w_r=w,
                q=q, r=r, x_e=e.x_e, y_e=e.y_e, z_e=e.z_e, theta_e=e.theta_e,
                psi_e=e.psi_e, theta_ed=theta_ed, psi_ed=psi_ed, u_F=u_F, sigma=sigma,
                xi_P=target.position[0], eta_P=target.position[1],
                zeta_P=target.position[2], theta_F=target.theta_F, psi_F=target.psi_F,
                X_tau=X_tau, n_p=propeller_speed(X_tau, sc.vehicle), delta_s=delta_s,
                delta_r=delta_r, d_hat_x=d_hat_x, d_hat_u=d_hat_u, d_hat_q=d_hat_q,
                d_hat_r=d_hat_r, s1=surge.s, s2=pitch.s, s3=yaw.s, V_surge=surge.V,
                V_pitch=pitch.V, V_yaw=yaw.V, u_w=wave[0], v_w=wave[1], w_w=wave[2],
            )
        return [*eta_dot, u_dot, v_dot, w_dot, q_dot, r_dot,
                0.0 if at_end else sigma_dot, d_xp_dot, X_rate, ds_rate, dr_rate,
                du_rate, dq_rate, dr_est_rate]

    def rk4_step(self, t: float, x: list[float], dt: float, theta_ed: float, psi_ed: float,
                 ) -> list[float]:
        """One classical Runge-Kutta step, then actuator clipping and the path-end clamp."""
        # The readable derivative is the Python reference: the lessons read it and patch
        # its laws (lesson 10); the fast path is the C engine (--engine c). Do not
        # integrate a second, fused copy of the loop here.
        f = self.derivative
        half = 0.5 * dt  # the first product of "a + 0.5 * dt * b", formed once
        sixth = dt / 6.0
        k1 = f(t, x, theta_ed, psi_ed)
        x2 = [a + half * b for a, b in zip(x, k1)]  # noqa: B905 - all 18 long
        k2 = f(t + half, x2, theta_ed, psi_ed)
        x3 = [a + half * b for a, b in zip(x, k2)]  # noqa: B905
        k3 = f(t + half, x3, theta_ed, psi_ed)
        x4 = [a + dt * b for a, b in zip(x, k3)]  # noqa: B905
        k4 = f(t + dt, x4, theta_ed, psi_ed)
        new = [a + sixth * (b + 2.0 * c + 2.0 * d + e)
               for a, b, c, d, e in zip(x, k1, k2, k3, k4)]  # noqa: B905
        lim = self.fin_limit
        new[I_XTAU] = min(max(new[I_XTAU], 0.0), self.thrust_limit)
        new[I_DS] = min(max(new[I_DS], -lim), lim)
        new[I_DR] = min(max(new[I_DR], -lim), lim)
        new[I_SIGMA] = min(new[I_SIGMA], float(self.path.n_segments))
        return new


def _integrate_period(loop: ClosedLoop, x: list[float], t: float, dt: float, n_sub: int,
                      cmd: GuidanceCommand) -> tuple[list[float], Divergence | None]:
    """x(t + n_sub dt) under the held command, by ``n_sub`` RK4 steps, each followed by
    the envelope check of the state. If the state leaves the envelope after step j, the
    period is abandoned: (x(t), the Divergence at t + (j + 1) dt). An arithmetic error in
    a step (overflow, division by zero, a math domain error: where the C core would carry
    inf or NaN on) counts as a non-finite state."""
    y = x
    for j in range(n_sub):
        try:
            y = loop.rk4_step(t + j * dt, y, dt, cmd.theta_ed, cmd.psi_ed)
        except (ArithmeticError, ValueError) as exc:
            if isinstance(exc, ParameterError):
                raise
            y = [math.nan] * len(y)
        left = state_violation(y)
        if left is not None:
            return x, Divergence(t + (j + 1) * dt, *left)
    return y, None


def simulate(
    scenario: Scenario,
    path: NaturalCubicSpline | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> Trajectory:
    """Run ``scenario`` and return its [`Trajectory`][auvlab.results.trajectory.Trajectory].

    The run ends at ``run.duration`` (``meta["stop_reason"] = "duration"``), when the
    virtual target reaches the end of the path (if ``run.stop_at_path_end``; "path end",
    the last sample is then the one before it got there), or when the run leaves the
    physical envelope of ``auvlab.model.envelope`` ("diverged"; ``meta["divergence"]``
    names the time, the signal and the likely setting; logged as a warning): the state is
    checked after every RK4 step (the run then ends with the sample before it; an
    arithmetic error in a step, overflow, division by zero or a math domain error, counts
    as a non-finite state), the position errors at every sample (that sample is then the
    last row). A failed QP holds the previous command; failures are counted in
    ``meta["qp_failures"]``.

    Args:
        scenario: the experiment.
        path: a prebuilt spline (defaults to one through ``scenario.path.waypoints``).
        progress: called as ``progress(t, duration)`` about once per simulated second.

    Raises:
        ParameterError: the run is outside the envelope at t = 0 (the start is more than
            1 km from the path): nothing was simulated, the error names the setting. A run
            that leaves later, even within the first period, returns its samples so far
            (at least the one at t = 0) with stop_reason "diverged".
    """
    loop = ClosedLoop(scenario, path)
    run = scenario.run
    T, n_sub = run.guidance_period, run.substeps
    dt = T / n_sub
    n_steps = int(math.floor(run.duration / T + 1e-9))
    report_every = max(1, round(1.0 / T))
    x = loop.initial_state()
    rows: list[tuple[float, ...]] = []
    record: dict[str, float] = {}
    stop_reason = "duration"
    divergence: Divergence | None = None
    reached_end = False
    qp_failures = 0
    t = 0.0
    path_length = loop.path.length()
    log.debug("scenario %s: %s guidance, waves %s, %d periods of T = %g s, %d RK4 substeps, "
              "path %.1f m through %d waypoints", scenario.name, scenario.guidance.law,
              scenario.waves.kind, n_steps, T, n_sub, path_length,
              len(scenario.path.waypoints))
    # the settings keep x(0) inside but for the distance from the path (checked here,
    # before the path-end test: a start far beyond the path's end is no "path end")
    left = state_violation(x) or error_violation(*loop.errors(x)[:3])
    if left is not None:
        divergence = Divergence(0.0, *left)
    for k in range(n_steps + 1):
        t = k * T
        if divergence is not None:
            break
        if run.stop_at_path_end and x[I_SIGMA] >= loop.path.n_segments:
            stop_reason, reached_end = "path end", True
            break
        cmd = loop.guidance_step(x)
        if cmd.status == "failed":
            qp_failures += 1
        loop.derivative(t, x, cmd.theta_ed, cmd.psi_ed, record=record)
        record.update(k_theta=cmd.k_theta, k_psi=cmd.k_psi, qp_time=cmd.solve_time,
                      qp_status=1.0 if cmd.status == "failed" else 0.0,
                      qp_iterations=float(cmd.iterations))
        rows.append(tuple(record[name] for name in SIGNALS))
        if progress is not None and k % report_every == 0:
            progress(t, run.duration)
        left = error_violation(record["x_e"], record["y_e"], record["z_e"])
        if left is not None:  # this sample is the last row
            divergence = Divergence(t, *left)
            break
        if k == n_steps:
            break
        x, divergence = _integrate_period(loop, x, t, dt, n_sub, cmd)
    if divergence is not None:
        if divergence.time == 0.0:
            raise divergence.as_error(scenario)
        stop_reason = "diverged"
    reached_end = reached_end or x[I_SIGMA] >= loop.path.n_segments
    if qp_failures:
        log.warning("scenario %s: %d guidance steps failed (previous command held)",
                    scenario.name, qp_failures)
    meta: dict[str, object] = {
        "scenario": scenario.name, "guidance": scenario.guidance.law,
        "qp_failures": qp_failures, "stop_reason": stop_reason,
        "reached_path_end": reached_end, "final_time": rows[-1][0] if rows else 0.0,
        "path_length": path_length,
    }
    if divergence is not None:
        meta["divergence"] = divergence.describe(scenario)
        log.warning("scenario %s diverged: %s", scenario.name, meta["divergence"])
    log.debug("scenario %s: stopped at t = %g s (%s), %d samples", scenario.name,
              meta["final_time"], stop_reason, len(rows))
    return Trajectory.from_rows(rows, SIGNALS, meta)
