"""Every number the closed loop uses, as frozen, validated dataclasses.

The paper (Sec. 5.2) lists the controller gains and MPC settings; it does *not* list the
REMUS 100 coefficients, the wave period and direction, nor the model uncertainty it
simulated. Those are chosen here, and every one is a setting of the schema
(auvlab.settings.schema: unit, range, description and source beside each field; see
docs/parameters.md, generated from it).

A [`Scenario`][auvlab.settings.scenario.Scenario] bundles them; it can be read from and
written to TOML ([`load_scenario()`][auvlab.settings.scenario.load_scenario],
[`scenario_to_toml()`][auvlab.settings.scenario.scenario_to_toml]). Unknown keys and
out-of-range values raise [`ParameterError`][auvlab.errors.ParameterError] naming the
TOML path before any work starts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvlab.errors import ParameterError, check_waypoints
from auvlab.settings.budgets import MAX_WAYPOINTS, check_run_work
from auvlab.settings.limits import (
    DEPTH_RANGE,
    HALF_PI_OPEN,
    MAX_HORIZONTAL,
    MAX_NC,
    MAX_NP,
    MIN_WATER_DEPTH,
    TINY,
)
from auvlab.settings.schema import from_mapping, section, setting, validate
from auvlab.settings.toml_io import dumps, read_toml
from auvlab.settings.vehicle import DEG, Remus100

__all__ = [
    "DEFAULT_WAYPOINTS", "DEG", "GRAVITY", "ControllerGains", "GuidanceSettings",
    "InitialState", "LOSSettings", "MPCSettings", "PathSettings", "PlantSettings",
    "Remus100", "RunSettings", "Scenario", "WaveComponentLimits", "WaveSettings", "Waypoint",
    "load_scenario", "read_toml", "scenario_from_mapping", "scenario_to_toml",
]

GRAVITY = 9.81  # m/s^2

PAPER = "paper Sec. 5.2"
AUVLAB = "auvlab choice"


@dataclass(frozen=True)
class PlantSettings:
    """What the simulated vehicle is, as opposed to what the controllers assume.

    ``model = "coupled"`` (default) integrates Prestero's 5-DOF equations with the
    added-mass, Munk and lift coupling terms, rigid-body Coriolis terms and the fin lift
    forces, which the controllers' model (18) ignores: that difference is the model
    uncertainty d of eq. (16). ``model = "nominal"`` integrates eq. (18) itself (d = 0),
    the "exact model" used to check each ADSMC loop's V-dot.
    ``hydro_scale`` multiplies every hydrodynamic damping, lift and fin coefficient of the
    plant (not of the controllers): 1.1 means the real vehicle has 10 % more of each.
    """

    model: str = setting("coupled", choices=("coupled", "nominal"),
                         doc="simulated vehicle: 'coupled' (Prestero 5-DOF) or 'nominal' "
                         "(eq. 18, d = 0)", source="auvlab choice (the paper does not say "
                         "what it simulated)")
    hydro_scale: float = setting(1.0, low=0.2, high=5.0, doc="factor on the plant's damping, "
                                 "lift and fin coefficients (model uncertainty)",
                                 source=AUVLAB)

    def __post_init__(self) -> None:
        validate(self, "plant")


def _velocity(doc: str) -> Any:
    return setting(0.0, unit="m/s", low=-10.0, high=10.0, doc=doc, source=AUVLAB)


@dataclass(frozen=True)
class InitialState:
    """Initial pose P_o(0) = [xi, eta, zeta, theta, psi] and body velocities.

    The paper gives the pose [0 0 3 0 -pi/2] (Sec. 5.2) but not the velocities; the vehicle
    is assumed to start at the design surge speed, so surge = None means u_r(0) = u_rd.
    """

    xi: float = setting(0.0, unit="m", low=-MAX_HORIZONTAL, high=MAX_HORIZONTAL,
                        doc="initial position xi", source=PAPER)
    eta: float = setting(0.0, unit="m", low=-MAX_HORIZONTAL, high=MAX_HORIZONTAL,
                         doc="initial position eta", source=PAPER)
    zeta: float = setting(3.0, unit="m", low=DEPTH_RANGE[0], high=DEPTH_RANGE[1],
                          doc="initial depth (positive down)", source=PAPER)
    theta: float = setting(0.0, unit="rad", low=-HALF_PI_OPEN, high=HALF_PI_OPEN,
                           doc="initial pitch", source=PAPER)
    psi: float = setting(-math.pi / 2, unit="rad", low=-1e3, high=1e3, doc="initial yaw",
                         source=PAPER)
    surge: float | None = setting(None, kind="float", optional=True, unit="m/s", low=-10.0,
                                  high=10.0, doc="initial surge u_r(0); none: run.u_rd",
                                  source=AUVLAB)
    sway: float = _velocity("initial sway v_r(0)")
    heave: float = _velocity("initial heave w_r(0)")
    pitch_rate: float = setting(0.0, unit="rad/s", low=-10.0, high=10.0,
                                doc="initial pitch rate q(0)", source=AUVLAB)
    yaw_rate: float = setting(0.0, unit="rad/s", low=-10.0, high=10.0,
                              doc="initial yaw rate r(0)", source=AUVLAB)

    def __post_init__(self) -> None:
        validate(self, "initial")

    def pose(self) -> tuple[float, float, float, float, float]:
        return (self.xi, self.eta, self.zeta, self.theta, self.psi)


def _gain(default: float, doc: str) -> Any:
    return setting(default, low=TINY, high=1000.0, doc=doc, source=PAPER)


@dataclass(frozen=True)
class ControllerGains:
    """Virtual target (26)-(29) and ADSMC (44)-(55) gains; defaults are Sec. 5.2's.

    k2 and k3 shape every adaptive switching gain eps = k2 (1 - exp(-k3 |s|)).
    """

    k_xp: float = _gain(1.1, "observer gain (26)")
    k1: float = _gain(0.6, "along-track gain (29)")
    k2: float = _gain(0.2, "switching-gain ceiling")
    k3: float = _gain(30.0, "switching-gain shape")
    k4: float = _gain(0.1, "surge adaptation (46)")
    k5: float = _gain(0.1, "surge reaching gain (46)")
    k6: float = _gain(0.1, "pitch kinematic gain (q_d)")
    k7: float = _gain(0.1, "pitch adaptation (51)")
    k8: float = _gain(0.1, "pitch reaching gain (51)")
    k9: float = _gain(0.1, "yaw kinematic gain (r_d)")
    k10: float = _gain(0.1, "yaw adaptation (55)")
    k11: float = _gain(0.1, "yaw reaching gain (55)")
    c1: float = _gain(2.0, "surge sliding surface (44)")
    c2: float = _gain(0.3, "pitch sliding surface (49)")
    c3: float = _gain(0.3, "yaw sliding surface (53)")

    def __post_init__(self) -> None:
        validate(self, "gains")


def _weight(default: float, doc: str, positive: bool = False) -> Any:
    return setting(default, low=TINY if positive else 0.0, high=1e9, doc=doc,
                   source=PAPER)


@dataclass(frozen=True)
class MPCSettings:
    """LTV-MPC guidance (31)-(43); defaults are Sec. 5.2's (Delta_L = 0.5 in waves).

    ``backend``: "daqp" (exact active-set box-QP, for long runs) or "cvxpy" (the readable
    reference with Parameters built once). ``hold_last_move`` keeps u_{k+Nc-1} applied
    after the control horizon instead of the paper's zero moves (35).
    """

    T1: float = setting(1.0, unit="s", low=1e-3, high=1e4,
                        doc="pitch-loop time constant (31); > run.guidance_period", source=PAPER)
    T2: float = setting(1.0, unit="s", low=1e-3, high=1e4,
                        doc="yaw-loop time constant (31); > run.guidance_period", source=PAPER)
    Nc: int = setting(3, low=1, high=50, fmu_range=(1, MAX_NC),
                      doc=f"control horizon N_c; <= Np (the FMU: <= {MAX_NC})", source=PAPER)
    Np: int = setting(6, low=1, high=MAX_NP, doc="prediction horizon N_p", source=PAPER)
    Q_max: float = _weight(1.0, "Q11/Q22 outside the boundary layer (42)", positive=True)
    Q_min: float = _weight(0.02, "Q11/Q22 inside the boundary layer (42); <= Q_max")
    Q33: float = _weight(2.0, "weight of theta_e (41)")
    Q44: float = _weight(1.0, "weight of psi_e (41)")
    R11: float = _weight(1.0, "weight of theta_ed moves (41)", positive=True)
    R22: float = _weight(1.0, "weight of psi_ed moves (41)", positive=True)
    Delta_L: float = setting(0.0, unit="m", low=0.0, high=1e4, doc="boundary layer (42)",
                             source="paper Sec. 5.2 (0.5 m in waves)")
    theta_ed_max: float = setting(math.pi / 4, unit="rad", low=TINY, high=HALF_PI_OPEN,
                                  doc="bound on theta_ed (36)", source=PAPER)
    psi_ed_max: float = setting(math.pi / 2, unit="rad", low=TINY, high=math.pi,
                                doc="bound on psi_ed (36)", source=PAPER)
    stability_constraints: bool = setting(True, doc="impose the stability conditions (40) "
                                          "on the first move", source="paper (40)")
    hold_last_move: bool = setting(False, doc="hold the last move after N_c instead of the "
                                   "paper's zero moves (35)", source="auvlab option")
    backend: str = setting("daqp", choices=("daqp", "cvxpy"), fmu="",
                           doc="QP back end: 'daqp' (exact box QP) or 'cvxpy' (reference)",
                           source="auvlab option")

    def __post_init__(self) -> None:
        validate(self, "guidance.mpc")
        if self.Nc > self.Np:
            raise ParameterError("guidance.mpc.Nc", self.Nc, f"an integer in [1, Np = {self.Np}]")
        if self.Q_min > self.Q_max:
            raise ParameterError("guidance.mpc.Q_min", self.Q_min,
                                 f"a number in [0, Q_max = {self.Q_max}]")


@dataclass(frozen=True)
class LOSSettings:
    """Line-of-sight guidance in the Serret-Frenet frame: psi_ed = -atan(y_e / Delta),
    theta_ed = atan(z_e / Delta). The paper's LOS-1 and LOS-2 use Delta = 5 m and 15 m."""

    lookahead: float = setting(5.0, unit="m", low=1e-3, high=1e4,
                               doc="lookahead distance Delta",
                               source="paper Sec. 5.2 (LOS-1 = 5 m, LOS-2 = 15 m)")
    theta_ed_max: float = setting(math.pi / 4, unit="rad", low=TINY, high=HALF_PI_OPEN,
                                  doc="command limit on theta_ed, as (36)", source=AUVLAB)
    psi_ed_max: float = setting(math.pi / 2, unit="rad", low=TINY, high=math.pi,
                                doc="command limit on psi_ed, as (36)", source=AUVLAB)

    def __post_init__(self) -> None:
        validate(self, "guidance.los")


@dataclass(frozen=True)
class GuidanceSettings:
    """Which guidance law produces the desired approach angles (theta_ed, psi_ed)."""

    law: str = setting("mpc", choices=("mpc", "los"),
                       doc="guidance law: 'mpc' (31)-(43) or 'los'", source="paper Sec. 5")
    mpc: MPCSettings = section(MPCSettings, doc="LTV-MPC settings")
    los: LOSSettings = section(LOSSettings, doc="LOS settings")

    def __post_init__(self) -> None:
        validate(self, "guidance")


@dataclass(frozen=True)
class WaveSettings:
    """Wave orbital velocity at the vehicle's depth, deep-water linear (Airy) theory.

    ``kind``: "none", "regular" (one component of height ``height`` and ``period``) or
    "irregular" (``components`` sinusoids sampled from a Pierson-Moskowitz or JONSWAP
    spectrum of significant height ``height`` and peak period ``period``, random phases
    from ``seed``). ``direction`` is the direction the waves travel to, in rad from the
    xi axis. The paper gives only the height (1 m); period 6 s and direction 45 deg
    (beam-on to the mean course of the default path) are this package's choices.
    """

    kind: str = setting("none", choices=("none", "regular", "irregular"), fmu="",
                        doc="'none', 'regular' or 'irregular'", source="paper: a 1 m wave")
    height: float = setting(1.0, unit="m", low=0.0, high=20.0, fmu="",
                            doc="wave height (irregular: significant height)",
                            source="paper Sec. 5.3")
    period: float = setting(6.0, unit="s", low=0.5, high=60.0, fmu="",
                            doc="wave period (irregular: peak period)", source=AUVLAB)
    direction: float = setting(45.0 * DEG, unit="rad", low=-1e3, high=1e3,
                               doc="direction the waves travel to, from the xi axis",
                               source=AUVLAB)
    phase: float = setting(0.0, unit="rad", low=-1e4, high=1e4, fmu="",
                           doc="phase of the regular wave", source=AUVLAB)
    spectrum: str = setting("pierson-moskowitz", choices=("pierson-moskowitz", "jonswap"),
                            fmu="", doc="spectrum of irregular waves", source=AUVLAB)
    components: int = setting(40, low=1, high=2000, fmu="",
                              doc="number of sinusoids of irregular waves", source=AUVLAB)
    peak_enhancement: float = setting(3.3, low=1.0, high=10.0, fmu="",
                                      doc="JONSWAP peak enhancement gamma",
                                      source="JONSWAP standard value")
    seed: int = setting(0, low=0, fmu="", doc="seed of the random phases (irregular)",
                        source=AUVLAB)
    water_depth: float = setting(math.inf, unit="m", low=MIN_WATER_DEPTH, high=1e5,
                                 allow_inf=True, fmu_range=(0.0, 1e5),
                                 doc="water depth h; inf: deep water (the FMU writes 0)",
                                 source=AUVLAB)

    def __post_init__(self) -> None:
        validate(self, "waves")

    @property
    def n_components(self) -> int:
        """Number of sinusoids evaluated per step (0 without waves)."""
        return {"none": 0, "regular": 1}.get(self.kind, self.components)


@dataclass(frozen=True)
class WaveComponentLimits:
    """Ranges of the FMU's wave-component arrays (``wave_components.amplitude[i]``, ...),
    derived from the wave settings by auvlab.model.waves.wave_components(); not settings
    (the waves reach the FMU only as components)."""

    amplitude: float = setting(0.5, unit="m", low=0.0, high=20.0,
                               doc="wave component amplitude a_i", source="derived")
    omega: float = setting(1.0, unit="rad/s", low=1e-3, high=100.0,
                           doc="wave component angular frequency omega_i", source="derived")
    wavenumber: float = setting(0.1, unit="1/m", low=1e-6, high=1e3,
                                doc="wave component wavenumber k_i", source="derived")
    phase: float = setting(0.0, unit="rad", low=-1e4, high=1e4,
                           doc="wave component phase phi_i", source="derived")


@dataclass(frozen=True)
class Waypoint:
    """One waypoint's coordinates (the FMU's ``path.xi[i]``, ``path.eta[i]``,
    ``path.zeta[i]``); the path must lie in the water (zeta positive down, >= 0)."""

    xi: float = setting(0.0, unit="m", low=-MAX_HORIZONTAL, high=MAX_HORIZONTAL,
                        fmu="path.xi", doc="waypoint xi", source=AUVLAB)
    eta: float = setting(0.0, unit="m", low=-MAX_HORIZONTAL, high=MAX_HORIZONTAL,
                         fmu="path.eta", doc="waypoint eta", source=AUVLAB)
    zeta: float = setting(5.0, unit="m", low=DEPTH_RANGE[0], high=DEPTH_RANGE[1],
                          fmu="path.zeta", doc="waypoint depth (positive down)",
                          source=AUVLAB)


# A fixed 6-waypoint path near the paper's path 1 (Fig. 2), used until a path is planned:
# from (0, -10, 5) to (100, -100, 5) at 5 m depth, threading between the hills of (58)
# with >= 0.8 m clearance, length 137.1 m, peak curvature 0.027 1/m (checked in tests).
DEFAULT_WAYPOINTS: tuple[tuple[float, float, float], ...] = (
    (0.0, -10.0, 5.0),
    (15.0, -30.0, 5.0),
    (33.0, -43.0, 5.0),
    (55.0, -65.0, 5.0),
    (73.0, -87.0, 5.0),
    (100.0, -100.0, 5.0),
)


@dataclass(frozen=True)
class PathSettings:
    """Waypoints (xi, eta, zeta) joined by the natural cubic spline (1)-(8)."""

    waypoints: tuple[tuple[float, float, float], ...] = setting(
        DEFAULT_WAYPOINTS, kind="points", item=Waypoint, fmu="",
        doc=f"waypoints [xi, eta, zeta] (m), 2 to {MAX_WAYPOINTS}, each distinct from the "
        "one before", source="auvlab fixed path near the paper's path 1 (Fig. 2)")

    def __post_init__(self) -> None:
        validate(self, "path")
        pts = self.waypoints
        if not 2 <= len(pts) <= MAX_WAYPOINTS:
            raise ParameterError("path.waypoints", len(pts),
                                 f"2 to {MAX_WAYPOINTS} waypoints")
        check_waypoints("path.waypoints", pts)  # each distinct from the one before


@dataclass(frozen=True)
class RunSettings:
    """Time base of the cascade: guidance sampled every ``guidance_period`` (the paper's
    T = 0.1 s) and held; plant, virtual target and ADSMC integrated by classical RK4 with
    ``substeps`` steps per guidance period."""

    u_rd: float = setting(1.0, unit="m/s", low=0.01, high=2.5,
                          doc="desired relative surge speed u_rd", source=AUVLAB)
    duration: float = setting(200.0, unit="s", low=0.0, high=1e5, low_open=True, fmu="",
                              doc="upper bound on the run; >= guidance_period",
                              source=AUVLAB)
    guidance_period: float = setting(0.1, unit="s", low=1e-3, high=10.0,
                                     doc="guidance period T", source=PAPER)
    substeps: int = setting(10, low=1, high=1000, doc="RK4 steps per guidance period",
                            source=AUVLAB)
    stop_at_path_end: bool = setting(True, doc="end the run when the virtual target "
                                     "reaches the path end", source=AUVLAB)

    def __post_init__(self) -> None:
        validate(self, "run")
        if self.duration < self.guidance_period:
            raise ParameterError("run.duration", self.duration, "at least one guidance "
                                 f"period, run.guidance_period = {self.guidance_period:g} s")
        check_run_work("run.duration", self.duration, samples=self.samples,
                       steps=self.samples * self.substeps)

    @property
    def dt(self) -> float:
        return self.guidance_period / self.substeps

    @property
    def samples(self) -> int:
        """Guidance samples of a run that lasts the whole duration."""
        return int(self.duration / self.guidance_period) + 1


@dataclass(frozen=True)
class Scenario:
    """One closed-loop experiment: vehicle, plant, gains, guidance, waves, path, run."""

    name: str = setting("scenario", max_length=200, fmu="", doc="the scenario's name",
                        source=AUVLAB)
    vehicle: Remus100 = section(Remus100, doc="REMUS 100 coefficients")
    plant: PlantSettings = section(PlantSettings, doc="the simulated vehicle")
    initial: InitialState = section(InitialState, doc="initial state")
    gains: ControllerGains = section(ControllerGains, doc="controller gains")
    guidance: GuidanceSettings = section(GuidanceSettings, doc="guidance law")
    waves: WaveSettings = section(WaveSettings, doc="waves")
    path: PathSettings = section(PathSettings, doc="the path")
    run: RunSettings = section(RunSettings, doc="time base")

    def __post_init__(self) -> None:
        validate(self, "")
        T = self.run.guidance_period
        mpc = self.guidance.mpc
        for name in ("T1", "T2"):
            if getattr(mpc, name) <= T:
                raise ParameterError(f"guidance.mpc.{name}", getattr(mpc, name),
                                     f"a time constant > run.guidance_period = {T:g} s "
                                     "(else 1 - T/T_i <= 0 in A_k of (34))")
        n = self.waves.n_components
        if n:  # wave work scales with steps x components
            irregular = self.waves.kind == "irregular"
            check_run_work("waves.components" if irregular else "run.duration",
                           self.waves.components if irregular else self.run.duration,
                           samples=self.run.samples,
                           steps=self.run.samples * self.run.substeps, wave_components=n)

    def with_changes(self, **sections: Mapping[str, Any] | Any) -> Scenario:
        """A copy with whole sections replaced or fields of sections updated.

        ``sc.with_changes(waves={"kind": "regular"}, guidance={"law": "los"})``
        """
        return from_mapping(self, sections)


def scenario_from_mapping(data: Mapping[str, Any], base: Scenario | None = None) -> Scenario:
    """Build a Scenario from nested mappings (TOML tables), starting from ``base``."""
    return from_mapping(base or Scenario(), data)


def load_scenario(path: str | Path, base: Scenario | None = None) -> Scenario:
    """Read a TOML file of overrides (tables named like Scenario's sections)."""
    return scenario_from_mapping(read_toml(path, "--config"), base)


def scenario_to_toml(scenario: Scenario) -> str:
    """Every field of ``scenario`` as TOML (units as comments) that
    [`load_scenario()`][auvlab.settings.scenario.load_scenario] reads back.

    Each section's text is remembered for that (immutable) section object, so the many
    scenarios of a sweep, which share most of their sections, are written cheaply."""
    return dumps(scenario)
