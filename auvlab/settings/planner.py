"""Settings of the IPSO-SP planner (Sec. 2.3.3 Step 1, values of Sec. 5.1), validated.

Every field is a setting of the schema (auvlab.settings.schema), checked when the object
is built, so a bad value stops before any work with a
[`ParameterError`][auvlab.errors.ParameterError] naming the field and the accepted range;
the sampling density is bounded by the memory and time budgets of auvlab.settings.budgets.
[`settings_from_mapping()`][auvlab.settings.planner.settings_from_mapping] reads overrides
(e.g. a TOML table); unknown keys are errors.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from auvlab.errors import ParameterError
from auvlab.settings.budgets import check_planner_work
from auvlab.settings.schema import from_mapping, section, setting, to_mapping, validate
from auvlab.settings.seabed import Seabed

METHODS = ("pso", "ipso")
#: The plane the swarm searches in, and how it starts (auvlab.planning.encoding).
PLANES = ("horizontal", "vertical", "3d")
INITIALISATIONS = ("line", "jitter", "lateral")
PSO_INERTIA = ("w_max", "w_min", "linear")

PAPER = "paper Sec. 5.1"
AUVLAB = "auvlab choice"


def _positive(default: float, doc: str, unit: str = "", source: str = PAPER) -> Any:
    return setting(default, unit=unit, low=0.0, low_open=True, doc=doc, source=source)


@dataclass(frozen=True)
class PlannerSettings:
    """Everything one planning run needs; defaults are the paper's Sec. 5.1.

    Each field's meaning, unit and source is in its schema entry (docs/parameters.md).
    """

    method: str = setting("ipso", choices=METHODS, doc="'ipso' (Sec. 2.2.2) or 'pso' "
                          "(eq. 9 only)", source="paper Sec. 2.2")
    n_segments: int = setting(5, low=2, high=100, doc="spline segments N_s (N_s - 1 free "
                              "waypoints)", source=PAPER)
    n_particles: int = setting(20, low=4, high=100_000, doc="swarm size N_PSO, even (half "
                               "global, half local particles)", source=PAPER)
    b1: float = _positive(2.0, "learning parameter b1 of (9)")
    b2: float = _positive(2.0, "learning parameter b2 of (9)")
    w_max: float = _positive(0.8, "inertia of the global particles (IPSO)")
    w_min: float = _positive(0.5, "inertia of the local particles (IPSO); <= w_max")
    v_max: float = _positive(1.0, "velocity clamp V_max per generation", "m")
    generations: int = setting(200, low=1, high=10_000_000, doc="iterations G_g",
                               source=PAPER)
    stall_limit: int = setting(10, low=1, high=10_000_000, doc="IPSO restart after G_L "
                               "stalled generations", source=PAPER)
    d_omega: float = setting(0.02, low=0.0, high=1.0, low_open=True,
                             doc="fitness sampling interval Delta omega of (14); 1 / d_omega "
                             "must be whole; bounded by the memory and time budgets",
                             source=PAPER)
    c_max: float = _positive(0.1, "curvature limit (10 m turning radius)", "1/m")
    start: tuple[float, float, float] = setting((0.0, -10.0, 5.0), kind="point",
                                                doc="fixed first waypoint (depth positive "
                                                "down, >= 0)", source=PAPER)
    end: tuple[float, float, float] = setting((100.0, -100.0, 5.0), kind="point",
                                              doc="fixed last waypoint (depth positive "
                                              "down, >= 0)", source=PAPER)
    plane: str = setting("horizontal", choices=PLANES, doc="'horizontal' (the paper; depth "
                         "of start fixed), 'vertical' or '3d'", source=PAPER)
    init: str = setting("lateral", choices=INITIALISATIONS, doc="swarm initialisation",
                        source=AUVLAB)
    init_spread: float = _positive(30.0, "half-width of the lateral offset of 'lateral'",
                                   "m", AUVLAB)
    init_depth_spread: float = setting(2.0, unit="m", low=0.0, doc="half-width of the depth "
                                       "offset of 'lateral' when depth is optimised",
                                       source=AUVLAB)
    clearance: float = setting(0.0, unit="m", low=0.0, doc="margin above the seabed that "
                               "counts in N1 (0: the paper's zeta_s > zeta_e)", source=AUVLAB)
    pso_inertia: str = setting("w_max", choices=PSO_INERTIA, doc="inertia of traditional "
                               "PSO", source=AUVLAB)
    dense_factor: int = setting(20, low=1, high=10_000, doc="the dense re-check samples at "
                                "d_omega / dense_factor", source=AUVLAB)
    seabed: Seabed = section(Seabed, doc="the hills of eq. (58)", source=PAPER)

    def __post_init__(self) -> None:
        validate(self, "")
        if self.n_particles % 2:
            raise ParameterError("n_particles", self.n_particles,
                                 "an even integer >= 4 (half global, half local particles)")
        if self.w_min > self.w_max:
            raise ParameterError("w_min", self.w_min, f"a number <= w_max = {self.w_max:g}")
        per = round(1.0 / self.d_omega)
        if not math.isclose(per * self.d_omega, 1.0, rel_tol=1e-9):
            raise ParameterError("d_omega", self.d_omega,
                                 "1 / n for a whole number n (e.g. 0.02 = 1/50)")
        samples = self.n_segments * per + 1
        check_planner_work(d_omega=self.d_omega, generations=self.generations,
                           particles=self.n_particles, samples=samples,
                           dense_samples=(samples - 1) * self.dense_factor + 1)
        start, end = self.start, self.end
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
        """A copy with ``changes`` applied (unknown keys are ParameterErrors)."""
        return from_mapping(self, changes)


def settings_to_mapping(settings: PlannerSettings) -> dict[str, Any]:
    """Plain nested dict (JSON/TOML-friendly) of every field."""
    return to_mapping(settings)


def settings_from_mapping(data: Mapping[str, Any],
                          base: PlannerSettings | None = None) -> PlannerSettings:
    """``base`` (default PlannerSettings()) with the keys of ``data`` replaced.

    A ``seabed`` table overrides fields of the seabed. Unknown keys raise ParameterError
    naming the key.
    """
    return from_mapping(base or PlannerSettings(), data)
