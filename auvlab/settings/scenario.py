"""Every number the closed loop uses, as frozen, validated dataclasses.

The paper (Sec. 5.2) lists the controller gains and MPC settings; it does *not* list the
REMUS 100 coefficients, the wave period and direction, nor the model uncertainty it
simulated. Those are chosen here, with their source beside each, and every one is a
parameter (see docs/parameters.md).

A [`Scenario`][auvlab.settings.scenario.Scenario] bundles them; it can be read from and written to
TOML
([`load_scenario()`][auvlab.settings.scenario.load_scenario],
[`scenario_to_toml()`][auvlab.settings.scenario.scenario_to_toml]). Unknown keys and out-of-range
values
raise [`ParameterError`][auvlab.errors.ParameterError] naming the field before any work starts.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, TypeVar

from auvlab.errors import (
    ParameterError,
    check_choice,
    check_finite,
    check_int,
    check_nonnegative,
    check_positive,
    check_range,
    check_waypoints,
)
from auvlab.settings.limits import MIN_FIN_MOMENT, MIN_WATER_DEPTH, check_in_range, enforce

DEG = math.pi / 180.0
GRAVITY = 9.81  # m/s^2


# --------------------------------------------------------------------------------------
# Vehicle
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Remus100:
    """REMUS 100 coefficients (Prestero, "Verification of a six-degree of freedom
    simulation model for the REMUS autonomous underwater vehicle", MIT MSc thesis 2001,
    Tables 4-x, as transcribed in public simulators). SI units; body axes x fwd, y stbd,
    z down; origin at the centre of buoyancy.

    Where public copies disagree the choice is noted. The thesis has no linear damping;
    the nominal model (18) takes its linear terms from the speed-dependent lift terms at
    the design speed (see [`NominalModel`][auvlab.model.vehicle.NominalModel]).
    """

    mass: float = 30.48  # kg, m
    weight: float = 299.0  # N, W = m g
    # N; the thesis has 306 N. Neutral by default: the paper's g(eta) has no heave force.
    buoyancy: float = 299.0
    length: float = 1.33  # m
    diameter: float = 0.191  # m
    I_yy: float = 3.45  # kg m^2
    I_zz: float = 3.45  # kg m^2
    z_g: float = 0.0196  # m, CG below CB
    # added mass
    X_udot: float = -0.93  # kg
    Y_vdot: float = -35.5  # kg
    Z_wdot: float = -35.5  # kg
    M_qdot: float = -4.88  # kg m^2/rad
    N_rdot: float = -4.88  # kg m^2/rad
    Y_rdot: float = 1.93  # kg m/rad
    Z_qdot: float = -1.93  # kg m/rad
    M_wdot: float = -1.93  # kg m
    N_vdot: float = 1.93  # kg m
    # quadratic (cross-flow) drag
    X_uu: float = -1.62  # kg/m, X_u|u|
    Y_vv: float = -131.0  # kg/m, Y_v|v|; copies print -1310, Prestero's formula gives ~-131
    Z_ww: float = -131.0  # kg/m, Z_w|w|
    M_qq: float = -188.0  # kg m^2/rad^2, M_q|q|
    N_rr: float = -94.0  # kg m^2/rad^2, N_r|r|
    Y_rr: float = 0.632  # kg m/rad^2
    Z_qq: float = -0.632  # kg m/rad^2
    M_ww: float = 3.18  # kg
    N_vv: float = -3.18  # kg
    # added-mass cross terms (surge)
    X_wq: float = -35.5  # kg/rad
    X_qq: float = -1.93  # kg m/rad
    X_vr: float = 35.5  # kg/rad
    X_rr: float = -1.93  # kg m/rad
    # body lift + added-mass Munk terms
    Y_uv: float = -28.6  # kg/m
    Y_ur: float = 5.22  # kg/rad
    Z_uw: float = -28.6  # kg/m
    Z_uq: float = -5.22  # kg/rad
    M_uw: float = 24.0  # kg (Munk moment, destabilising)
    M_uq: float = -2.0  # kg m/rad
    N_uv: float = -24.0  # kg
    N_ur: float = -2.0  # kg m/rad
    # fins (signs as in the thesis; both moment coefficients are negative)
    Y_uudr: float = 9.64  # kg/(m rad)
    Z_uuds: float = -9.64  # kg/(m rad)
    M_uuds: float = -6.15  # kg/rad   -> k_delta (pitch) = M_uuds u_r^2
    N_uudr: float = -6.15  # kg/rad   -> k_delta (yaw)   = N_uudr u_r^2
    # propeller, eq. (47)
    prop_diameter: float = 0.1397  # m, 5.5 in
    thrust_coefficient: float = 0.1  # K_T, assumed (not in the paper)
    water_density: float = 1025.0  # kg/m^3
    # actuator limits (public REMUS simulators: 15-20 deg fins, 1525 rpm)
    fin_limit: float = 20.0 * DEG  # rad
    max_rpm: float = 1525.0  # rpm

    def __post_init__(self) -> None:
        for f in fields(self):
            check_finite(f"vehicle.{f.name}", getattr(self, f.name))
        for name in ("mass", "weight", "buoyancy", "length", "diameter", "I_yy", "I_zz",
                     "prop_diameter", "thrust_coefficient", "water_density", "max_rpm"):
            check_positive(f"vehicle.{name}", getattr(self, name))
        check_range("vehicle.fin_limit", self.fin_limit, 0.0, math.pi / 2, low_open=True)
        inertia = (self.mass - self.X_udot, self.I_yy - self.M_qdot, self.I_zz - self.N_rdot)
        if min(inertia) <= 0:
            raise ParameterError("vehicle.X_udot/M_qdot/N_rdot", (self.X_udot, self.M_qdot,
                                 self.N_rdot), "added mass that keeps m - X_udot, "
                                 "I_yy - M_qdot and I_zz - N_rdot positive")
        if self.M_uuds == 0 or self.N_uudr == 0:
            raise ParameterError("vehicle.M_uuds/N_uudr", (self.M_uuds, self.N_uudr),
                                 "non-zero fin moment coefficients (the laws divide by them)")
        enforce(self, "vehicle")  # the shared range table (auvlab.settings.limits)
        for name in ("M_uuds", "N_uudr"):
            if abs(getattr(self, name)) < MIN_FIN_MOMENT:
                raise ParameterError(f"vehicle.{name}", getattr(self, name),
                                     f"a fin moment coefficient with |x| >= {MIN_FIN_MOMENT}")

    @property
    def max_thrust(self) -> float:
        """X_tau at the rpm limit, inverting eq. (47): K_T rho D^4 n^2 (n in rev/s)."""
        n = self.max_rpm / 60.0
        return self.thrust_coefficient * self.water_density * self.prop_diameter**4 * n * n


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

    model: str = "coupled"
    hydro_scale: float = 1.0

    def __post_init__(self) -> None:
        check_choice("plant.model", self.model, ("coupled", "nominal"))
        check_range("plant.hydro_scale", self.hydro_scale, 0.2, 5.0)


@dataclass(frozen=True)
class InitialState:
    """Initial pose P_o(0) = [xi, eta, zeta, theta, psi] and body velocities.

    The paper gives the pose [0 0 3 0 -pi/2] (Sec. 5.2) but not the velocities; the vehicle
    is assumed to start at the design surge speed, so surge = None means u_r(0) = u_rd.
    """

    xi: float = 0.0  # m
    eta: float = 0.0  # m
    zeta: float = 3.0  # m, depth (positive down)
    theta: float = 0.0  # rad
    psi: float = -math.pi / 2  # rad
    surge: float | None = None  # m/s, None -> u_rd
    sway: float = 0.0
    heave: float = 0.0
    pitch_rate: float = 0.0
    yaw_rate: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if v is not None:
                check_finite(f"initial.{f.name}", v)
        check_range("initial.theta", self.theta, -math.pi / 2, math.pi / 2, low_open=True,
                    high_open=True)
        enforce(self, "initial")

    def pose(self) -> tuple[float, float, float, float, float]:
        return (self.xi, self.eta, self.zeta, self.theta, self.psi)


# --------------------------------------------------------------------------------------
# Controllers
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ControllerGains:
    """Virtual target (26)-(29) and ADSMC (44)-(55) gains; defaults are Sec. 5.2's.

    k2 and k3 shape every adaptive switching gain eps = k2 (1 - exp(-k3 |s|)).
    """

    k_xp: float = 1.1  # observer gain (26)
    k1: float = 0.6  # along-track gain (29)
    k2: float = 0.2  # switching-gain ceiling
    k3: float = 30.0  # switching-gain shape
    k4: float = 0.1  # surge adaptation (46)
    k5: float = 0.1  # surge reaching gain (46)
    k6: float = 0.1  # pitch kinematic gain (q_d)
    k7: float = 0.1  # pitch adaptation (51)
    k8: float = 0.1  # pitch reaching gain (51)
    k9: float = 0.1  # yaw kinematic gain (r_d)
    k10: float = 0.1  # yaw adaptation (55)
    k11: float = 0.1  # yaw reaching gain (55)
    c1: float = 2.0  # surge sliding surface (44)
    c2: float = 0.3  # pitch sliding surface (49)
    c3: float = 0.3  # yaw sliding surface (53)

    def __post_init__(self) -> None:
        for f in fields(self):
            check_range(f"gains.{f.name}", getattr(self, f.name), 0.0, 1000.0, low_open=True)
        enforce(self, "gains")


@dataclass(frozen=True)
class MPCSettings:
    """LTV-MPC guidance (31)-(43); defaults are Sec. 5.2's (Delta_L = 0.5 in waves).

    ``backend``: "daqp" (exact active-set box-QP, for long runs) or "cvxpy" (the readable
    reference with Parameters built once). ``hold_last_move`` keeps u_{k+Nc-1} applied
    after the control horizon instead of the paper's zero moves (35).
    """

    T1: float = 1.0  # s, pitch-loop time constant (31)
    T2: float = 1.0  # s, yaw-loop time constant (31)
    Nc: int = 3
    Np: int = 6
    Q_max: float = 1.0
    Q_min: float = 0.02
    Q33: float = 2.0
    Q44: float = 1.0
    R11: float = 1.0
    R22: float = 1.0
    Delta_L: float = 0.0  # m, boundary layer (42)
    theta_ed_max: float = math.pi / 4  # rad, (36)
    psi_ed_max: float = math.pi / 2  # rad, (36)
    stability_constraints: bool = True  # (40)
    hold_last_move: bool = False
    backend: str = "daqp"

    def __post_init__(self) -> None:
        check_positive("guidance.mpc.T1", self.T1)
        check_positive("guidance.mpc.T2", self.T2)
        check_int("guidance.mpc.Nc", self.Nc, 1, 50)
        check_int("guidance.mpc.Np", self.Np, 1, 200)
        if self.Nc > self.Np:
            raise ParameterError("guidance.mpc.Nc", self.Nc, f"an integer in [1, Np = {self.Np}]")
        check_positive("guidance.mpc.Q_max", self.Q_max)
        check_nonnegative("guidance.mpc.Q_min", self.Q_min)
        if self.Q_min > self.Q_max:
            raise ParameterError("guidance.mpc.Q_min", self.Q_min,
                                 f"a number in [0, Q_max = {self.Q_max}]")
        check_nonnegative("guidance.mpc.Q33", self.Q33)
        check_nonnegative("guidance.mpc.Q44", self.Q44)
        check_positive("guidance.mpc.R11", self.R11)
        check_positive("guidance.mpc.R22", self.R22)
        check_nonnegative("guidance.mpc.Delta_L", self.Delta_L)
        check_range("guidance.mpc.theta_ed_max", self.theta_ed_max, 0.0, math.pi / 2, low_open=True,
                    high_open=True)
        check_range("guidance.mpc.psi_ed_max", self.psi_ed_max, 0.0, math.pi, low_open=True)
        check_choice("guidance.mpc.backend", self.backend, ("daqp", "cvxpy"))
        enforce(self, "mpc", "guidance.mpc")


@dataclass(frozen=True)
class LOSSettings:
    """Line-of-sight guidance in the Serret-Frenet frame: psi_ed = -atan(y_e / Delta),
    theta_ed = atan(z_e / Delta). The paper's LOS-1 and LOS-2 use Delta = 5 m and 15 m."""

    lookahead: float = 5.0  # m
    theta_ed_max: float = math.pi / 4
    psi_ed_max: float = math.pi / 2

    def __post_init__(self) -> None:
        check_range("guidance.los.lookahead", self.lookahead, 0.0, 1e4, low_open=True)
        check_range("guidance.los.theta_ed_max", self.theta_ed_max, 0.0, math.pi / 2, low_open=True,
                    high_open=True)
        check_range("guidance.los.psi_ed_max", self.psi_ed_max, 0.0, math.pi, low_open=True)
        enforce(self, "los", "guidance.los")


@dataclass(frozen=True)
class GuidanceSettings:
    """Which guidance law produces the desired approach angles (theta_ed, psi_ed)."""

    law: str = "mpc"
    mpc: MPCSettings = field(default_factory=MPCSettings)
    los: LOSSettings = field(default_factory=LOSSettings)

    def __post_init__(self) -> None:
        check_choice("guidance.law", self.law, ("mpc", "los"))


# --------------------------------------------------------------------------------------
# Environment
# --------------------------------------------------------------------------------------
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

    kind: str = "none"
    height: float = 1.0  # m
    period: float = 6.0  # s
    direction: float = 45.0 * DEG  # rad
    phase: float = 0.0  # rad, regular wave only
    spectrum: str = "pierson-moskowitz"
    components: int = 40
    peak_enhancement: float = 3.3  # JONSWAP gamma
    seed: int = 0
    water_depth: float = math.inf  # m; finite -> finite-depth dispersion

    def __post_init__(self) -> None:
        check_choice("waves.kind", self.kind, ("none", "regular", "irregular"))
        check_range("waves.height", self.height, 0.0, 20.0)
        check_range("waves.period", self.period, 0.5, 60.0)
        check_finite("waves.direction", self.direction)
        check_finite("waves.phase", self.phase)
        check_choice("waves.spectrum", self.spectrum, ("pierson-moskowitz", "jonswap"))
        check_int("waves.components", self.components, 1, 2000)
        check_range("waves.peak_enhancement", self.peak_enhancement, 1.0, 10.0)
        check_int("waves.seed", self.seed, 0)
        if not (self.water_depth == math.inf or MIN_WATER_DEPTH <= self.water_depth <= 1e5):
            raise ParameterError("waves.water_depth", self.water_depth,
                                 f"a number in [{MIN_WATER_DEPTH}, 1e5] or inf")


# --------------------------------------------------------------------------------------
# Path and run
# --------------------------------------------------------------------------------------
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

    waypoints: tuple[tuple[float, float, float], ...] = DEFAULT_WAYPOINTS

    def __post_init__(self) -> None:
        object.__setattr__(self, "waypoints", check_waypoints("path.waypoints", self.waypoints))
        for i, point in enumerate(self.waypoints):
            for axis, value in zip(("xi", "eta", "zeta"), point, strict=True):
                check_in_range(f"path.waypoints[{i}]", value, f"path.{axis}")


@dataclass(frozen=True)
class RunSettings:
    """Time base of the cascade: guidance sampled every ``guidance_period`` (the paper's
    T = 0.1 s) and held; plant, virtual target and ADSMC integrated by classical RK4 with
    ``substeps`` steps per guidance period."""

    u_rd: float = 1.0  # m/s, desired relative surge speed
    duration: float = 200.0  # s, upper bound on the run
    guidance_period: float = 0.1  # s, T
    substeps: int = 10
    stop_at_path_end: bool = True

    def __post_init__(self) -> None:
        check_range("run.u_rd", self.u_rd, 0.0, 2.5, low_open=True)
        check_range("run.duration", self.duration, 0.0, 1e5, low_open=True)
        check_range("run.guidance_period", self.guidance_period, 1e-3, 10.0)
        check_int("run.substeps", self.substeps, 1, 1000)
        check_in_range("run.u_rd", self.u_rd, "run.u_rd")

    @property
    def dt(self) -> float:
        return self.guidance_period / self.substeps


@dataclass(frozen=True)
class Scenario:
    """One closed-loop experiment: vehicle, plant, gains, guidance, waves, path, run."""

    name: str = "scenario"
    vehicle: Remus100 = field(default_factory=Remus100)
    plant: PlantSettings = field(default_factory=PlantSettings)
    initial: InitialState = field(default_factory=InitialState)
    gains: ControllerGains = field(default_factory=ControllerGains)
    guidance: GuidanceSettings = field(default_factory=GuidanceSettings)
    waves: WaveSettings = field(default_factory=WaveSettings)
    path: PathSettings = field(default_factory=PathSettings)
    run: RunSettings = field(default_factory=RunSettings)

    def __post_init__(self) -> None:
        T = self.run.guidance_period
        mpc = self.guidance.mpc
        for name in ("T1", "T2"):
            if getattr(mpc, name) <= T:
                raise ParameterError(f"guidance.mpc.{name}", getattr(mpc, name),
                                     f"a time constant > run.guidance_period = {T:g} s "
                                     "(else 1 - T/T_i <= 0 in A_k of (34))")

    def with_changes(self, **sections: Mapping[str, Any] | Any) -> Scenario:
        """A copy with whole sections replaced or fields of sections updated.

        ``sc.with_changes(waves={"kind": "regular"}, guidance={"law": "los"})``
        """
        return _apply_overrides(self, sections, prefix="")


# --------------------------------------------------------------------------------------
# TOML
# --------------------------------------------------------------------------------------
T = TypeVar("T")


def _apply_overrides(obj: T, values: Mapping[str, Any], prefix: str) -> T:
    """Return ``obj`` with ``values`` applied; nested mappings recurse into sub-dataclasses.
    Unknown keys raise ParameterError naming the key and the known ones."""
    if not dataclasses.is_dataclass(obj):
        raise TypeError(obj)
    known = _field_names(obj)
    changes: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if key not in known:
            raise ParameterError(name, value, "a known key: " + ", ".join(sorted(known)))
        current = getattr(obj, key)
        section = _is_section(current)
        if section and isinstance(value, type(current)):
            changes[key] = value  # a whole section replaced
        elif section:
            if not isinstance(value, Mapping):
                raise ParameterError(name, value, f"a table of {type(current).__name__} "
                                     "fields, e.g. [" + name + "]")
            changes[key] = _apply_overrides(current, value, prefix=f"{name}.")
        else:
            changes[key] = _coerce(name, current, value)
    return replace(obj, **changes)


def _coerce(name: str, current: Any, value: Any) -> Any:
    """Light type coercion for TOML values: ints for floats, lists for tuples."""
    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise ParameterError(name, value, "true or false")
        return value
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(current, tuple) and isinstance(value, list):
        return tuple(tuple(v) if isinstance(v, list) else v for v in value)
    if current is None and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def scenario_from_mapping(data: Mapping[str, Any], base: Scenario | None = None) -> Scenario:
    """Build a Scenario from nested mappings (TOML tables), starting from ``base``."""
    return _apply_overrides(base or Scenario(), data, prefix="")


def load_scenario(path: str | Path, base: Scenario | None = None) -> Scenario:
    """Read a TOML file of overrides (tables named like Scenario's sections)."""
    return scenario_from_mapping(read_toml(path, "--config"), base)


def read_toml(path: str | Path, field_name: str = "config") -> dict[str, Any]:
    """The tables of a TOML file; an unreadable or malformed file is a ParameterError
    naming ``field_name`` (the option that gave the path)."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise ParameterError(field_name, str(path),
                             f"a readable TOML file ({exc.strerror or exc})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(field_name, str(path), f"valid TOML ({exc})") from exc


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


#: TOML lines of section objects already written, keyed by identity (frozen dataclasses
#: are immutable, and the sections a sweep's cases share are shared objects); the object
#: is kept in the value so its id cannot be reused while the entry lives.
_TOML_SECTIONS: dict[tuple[str, int], tuple[Any, tuple[str, ...]]] = {}
_TOML_SECTIONS_MAX = 4096
#: Per dataclass type: its field names (field order).
_FIELD_NAMES: dict[type, tuple[str, ...]] = {}


def _is_section(v: Any) -> bool:
    """dataclasses.is_dataclass(v) for an instance (a dataclass *class* is not a value
    here), without its extra checks."""
    return hasattr(type(v), "__dataclass_fields__")


def _field_names(obj: Any) -> tuple[str, ...]:
    cls = type(obj)
    names = _FIELD_NAMES.get(cls)
    if names is None:
        names = _FIELD_NAMES[cls] = tuple(f.name for f in fields(obj))
    return names


def _toml_section(prefix: str, obj: Any) -> tuple[str, ...]:
    """The lines of table ``[prefix]`` (and its sub-tables) for one section object."""
    key = (prefix, id(obj))
    hit = _TOML_SECTIONS.get(key)
    if hit is not None and hit[0] is obj:
        return hit[1]
    scalars, subs = [], []
    for name in _field_names(obj):
        v = getattr(obj, name)
        (subs if _is_section(v) else scalars).append((name, v))
    lines = ["", f"[{prefix}]"]
    for k, v in scalars:
        if v is not None:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in subs:
        lines.extend(_toml_section(f"{prefix}.{k}", v))
    out = tuple(lines)
    if len(_TOML_SECTIONS) >= _TOML_SECTIONS_MAX:
        _TOML_SECTIONS.clear()
    _TOML_SECTIONS[key] = (obj, out)
    return out


def scenario_to_toml(scenario: Scenario) -> str:
    """Every field of ``scenario`` as TOML that
    [`load_scenario()`][auvlab.settings.scenario.load_scenario]
    reads back.

    Each section's text is remembered for that (immutable) section object, so the many
    scenarios of a sweep, which share most of their sections, are written cheaply; the
    text is the same as writing every field afresh."""
    lines = [f"name = {_toml_value(scenario.name)}"]
    for name in _field_names(scenario):
        v = getattr(scenario, name)
        if _is_section(v):
            lines.extend(_toml_section(name, v))
    return "\n".join(lines) + "\n"
