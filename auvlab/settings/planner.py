"""Settings of the IPSO-SP planner (Sec. 2.3.3 Step 1, values of Sec. 5.1), validated.

Every field is checked when the object is built, so a bad value stops before any work with
a [`ParameterError`][auvlab.errors.ParameterError] naming the field and the accepted range.
[`settings_from_mapping()`][auvlab.settings.planner.settings_from_mapping] reads overrides
(e.g. a TOML table); unknown keys are errors.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

from auvlab.errors import (
    ParameterError,
    check_choice,
    check_int,
    check_nonnegative,
    check_positive,
)
from auvlab.planning.encoding import INITIALISATIONS, PLANES
from auvlab.planning.seabed import Seabed

METHODS = ("pso", "ipso")
PSO_INERTIA = ("w_max", "w_min", "linear")


def _point(name: str, value: Any) -> tuple[float, float, float]:
    try:
        pt = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "three numbers [xi, eta, zeta]") from None
    if len(pt) != 3 or not all(math.isfinite(c) for c in pt):
        raise ParameterError(name, value, "three finite numbers [xi, eta, zeta]")
    return pt  # type: ignore[return-value]


@dataclass(frozen=True)
class PlannerSettings:
    """Everything one planning run needs; defaults are the paper's Sec. 5.1.

    Attributes (paper symbols in brackets):
        method: "ipso" (Sec. 2.2.2) or "pso" (eq. 9 only).
        n_segments [N_s]: spline segments; N_s - 1 free waypoints.
        n_particles [N_PSO]: swarm size, even and >= 4 (half global, half local).
        b1, b2: learning parameters of (9).
        w_max, w_min: inertia of the global / local particles (IPSO).
        v_max [V_max]: velocity clamp, metres per generation.
        generations [G_g]: iterations; stall_limit [G_L]: IPSO restart after G_L stalls.
        d_omega [Delta omega]: fitness sampling of omega; 1 / d_omega must be whole.
        c_max: curvature limit, 1/m (10 m turning radius -> 0.1).
        start, end: fixed end waypoints (xi, eta, zeta), depth positive down.
        plane: "horizontal" (paper; depth of ``start`` fixed), "vertical" or "3d".
        init: swarm initialisation "line" | "jitter" | "lateral" (see encoding.py).
        init_spread: half-width (m) of the lateral offset of "lateral".
        init_depth_spread: half-width (m) of the depth offset of "lateral" when depth is
            optimised.
        clearance: margin (m): a sample closer than this above the seabed counts in N1
            (0 = the paper's zeta_s > zeta_e).
        pso_inertia: inertia of traditional PSO: "w_max", "w_min" or "linear".
        dense_factor: the dense re-check samples at d_omega / dense_factor.
        seabed: the hills of eq. (58).
    """

    method: str = "ipso"
    n_segments: int = 5
    n_particles: int = 20
    b1: float = 2.0
    b2: float = 2.0
    w_max: float = 0.8
    w_min: float = 0.5
    v_max: float = 1.0
    generations: int = 200
    stall_limit: int = 10
    d_omega: float = 0.02
    c_max: float = 0.1
    start: tuple[float, float, float] = (0.0, -10.0, 5.0)
    end: tuple[float, float, float] = (100.0, -100.0, 5.0)
    plane: str = "horizontal"
    init: str = "lateral"
    init_spread: float = 30.0
    init_depth_spread: float = 2.0
    clearance: float = 0.0
    pso_inertia: str = "w_max"
    dense_factor: int = 20
    seabed: Seabed = field(default_factory=Seabed)

    def __post_init__(self) -> None:
        check_choice("method", self.method, METHODS)
        check_int("n_segments", self.n_segments, 2, 100)
        check_int("n_particles", self.n_particles, 4, 100_000)
        if self.n_particles % 2:
            raise ParameterError("n_particles", self.n_particles,
                                 "an even integer >= 4 (half global, half local particles)")
        for name in ("b1", "b2", "w_max", "w_min", "v_max", "c_max", "init_spread"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        if self.w_min > self.w_max:
            raise ParameterError("w_min", self.w_min, f"a number <= w_max = {self.w_max:g}")
        check_int("generations", self.generations, 1, 10_000_000)
        check_int("stall_limit", self.stall_limit, 1, 10_000_000)
        d = check_positive("d_omega", self.d_omega)
        if d > 1.0:
            raise ParameterError("d_omega", self.d_omega, "a number in (0, 1]")
        per = round(1.0 / d)
        if not math.isclose(per * d, 1.0, rel_tol=1e-9):
            raise ParameterError("d_omega", self.d_omega,
                                 "1 / n for a whole number n (e.g. 0.02 = 1/50)")
        object.__setattr__(self, "d_omega", d)
        object.__setattr__(self, "init_depth_spread",
                           check_nonnegative("init_depth_spread", self.init_depth_spread))
        object.__setattr__(self, "clearance", check_nonnegative("clearance", self.clearance))
        check_int("dense_factor", self.dense_factor, 1, 10_000)
        check_choice("plane", self.plane, PLANES)
        check_choice("init", self.init, INITIALISATIONS)
        check_choice("pso_inertia", self.pso_inertia, PSO_INERTIA)
        if not isinstance(self.seabed, Seabed):
            raise ParameterError("seabed", self.seabed, "a Seabed")
        start, end = _point("start", self.start), _point("end", self.end)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        if math.dist(start, end) < 1e-6:
            raise ParameterError("end", end, "a point distinct from start")
        for name, pt in (("start", start), ("end", end)):
            if pt[2] < 0.0:
                raise ParameterError(name, pt, "a depth zeta >= 0 (below the surface)")
            water = float(self.seabed.depth(pt[0], pt[1])) - pt[2]
            if water < self.clearance:
                raise ParameterError(
                    name, pt, f"a point in open water: the seabed there is at depth "
                    f"{water + pt[2]:.3f} m, the point needs >= {self.clearance:g} m above it")
        if self.plane == "horizontal" and start[2] != end[2]:
            raise ParameterError("end", end, f"the start's depth {start[2]:g} m in the "
                                 "horizontal plane (depth is fixed there)")
        if self.plane == "vertical" and start[0] == end[0]:
            raise ParameterError("end", end, "xi different from the start's in the vertical "
                                 "plane (the plane is spanned along xi)")

    @property
    def dense_d_omega(self) -> float:
        """Sampling interval of the dense re-check."""
        return self.d_omega / self.dense_factor

    def with_changes(self, **changes: Any) -> PlannerSettings:
        return replace(self, **changes)


def settings_to_mapping(settings: PlannerSettings) -> dict[str, Any]:
    """Plain nested dict (JSON/TOML-friendly) of every field."""
    out: dict[str, Any] = {}
    for f in fields(settings):
        v = getattr(settings, f.name)
        if isinstance(v, Seabed):
            v = {g.name: getattr(v, g.name) for g in fields(v)}
        out[f.name] = list(v) if isinstance(v, tuple) else v
    return out


def settings_from_mapping(data: Mapping[str, Any],
                          base: PlannerSettings | None = None) -> PlannerSettings:
    """``base`` (default PlannerSettings()) with the keys of ``data`` replaced.

    A ``seabed`` table overrides fields of the seabed. Unknown keys raise ParameterError
    naming the key.
    """
    base = base or PlannerSettings()
    known = {f.name for f in fields(base)}
    changes: dict[str, Any] = {}
    for key, value in data.items():
        if key not in known:
            raise ParameterError(key, value, "a known key: " + ", ".join(sorted(known)))
        if key == "seabed":
            if not isinstance(value, Mapping):
                raise ParameterError("seabed", value, "a table of seabed fields")
            sb_known = {f.name for f in fields(Seabed)}
            for k in value:
                if k not in sb_known:
                    raise ParameterError(f"seabed.{k}", value[k],
                                         "a known key: " + ", ".join(sorted(sb_known)))
            value = replace(base.seabed, **dict(value))
        elif isinstance(getattr(base, key), float) and isinstance(value, int) \
                and not isinstance(value, bool):
            value = float(value)
        changes[key] = value
    return replace(base, **changes)
