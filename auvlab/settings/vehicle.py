"""The REMUS 100 coefficients the controllers and the simulated plant use, each one a
setting of the schema (unit, range, source)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from auvlab.errors import ParameterError
from auvlab.settings.limits import MAX_COEFFICIENT, MIN_FIN_MOMENT, TINY
from auvlab.settings.schema import setting, validate

DEG = math.pi / 180.0

PRESTERO = "Prestero (2001) thesis, as transcribed in public simulators"


def _coef(default: float, unit: str, doc: str, source: str = PRESTERO,
          positive: bool = False) -> Any:
    """A vehicle coefficient: any finite number of at most MAX_COEFFICIENT in magnitude
    (a positive quantity: at least TINY)."""
    return setting(default, unit=unit, low=TINY if positive else -MAX_COEFFICIENT,
                   high=MAX_COEFFICIENT, doc=doc, source=source)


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

    mass: float = _coef(30.48, "kg", "mass m", positive=True)
    weight: float = _coef(299.0, "N", "weight W = m g", positive=True)
    buoyancy: float = _coef(299.0, "N", "buoyancy B; neutral by default as the paper's "
                            "g(eta) has no heave force", "auvlab choice (the thesis has "
                            "306 N)", positive=True)
    length: float = _coef(1.33, "m", "hull length", positive=True)
    diameter: float = _coef(0.191, "m", "hull diameter", positive=True)
    I_yy: float = _coef(3.45, "kg.m2", "pitch moment of inertia", positive=True)
    I_zz: float = _coef(3.45, "kg.m2", "yaw moment of inertia", positive=True)
    z_g: float = _coef(0.0196, "m", "centre of gravity below the centre of buoyancy")
    X_udot: float = _coef(-0.93, "kg", "added mass, surge")
    Y_vdot: float = _coef(-35.5, "kg", "added mass, sway")
    Z_wdot: float = _coef(-35.5, "kg", "added mass, heave")
    M_qdot: float = _coef(-4.88, "kg.m2/rad", "added inertia, pitch")
    N_rdot: float = _coef(-4.88, "kg.m2/rad", "added inertia, yaw")
    Y_rdot: float = _coef(1.93, "kg.m/rad", "added mass, sway from yaw rate")
    Z_qdot: float = _coef(-1.93, "kg.m/rad", "added mass, heave from pitch rate")
    M_wdot: float = _coef(-1.93, "kg.m", "added mass, pitch from heave")
    N_vdot: float = _coef(1.93, "kg.m", "added mass, yaw from sway")
    X_uu: float = _coef(-1.62, "kg/m", "cross-flow drag X_u|u|")
    Y_vv: float = _coef(-131.0, "kg/m", "cross-flow drag Y_v|v|",
                        PRESTERO + "; copies print -1310, Prestero's formula gives ~-131")
    Z_ww: float = _coef(-131.0, "kg/m", "cross-flow drag Z_w|w|")
    M_qq: float = _coef(-188.0, "kg.m2/rad2", "cross-flow drag M_q|q|")
    N_rr: float = _coef(-94.0, "kg.m2/rad2", "cross-flow drag N_r|r|")
    Y_rr: float = _coef(0.632, "kg.m/rad2", "cross-flow drag Y_r|r|")
    Z_qq: float = _coef(-0.632, "kg.m/rad2", "cross-flow drag Z_q|q|")
    M_ww: float = _coef(3.18, "kg", "cross-flow drag M_w|w|")
    N_vv: float = _coef(-3.18, "kg", "cross-flow drag N_v|v|")
    X_wq: float = _coef(-35.5, "kg/rad", "added-mass cross term, surge")
    X_qq: float = _coef(-1.93, "kg.m/rad", "added-mass cross term, surge")
    X_vr: float = _coef(35.5, "kg/rad", "added-mass cross term, surge")
    X_rr: float = _coef(-1.93, "kg.m/rad", "added-mass cross term, surge")
    Y_uv: float = _coef(-28.6, "kg/m", "body lift and Munk force, sway")
    Y_ur: float = _coef(5.22, "kg/rad", "added-mass and fin force, sway from yaw rate")
    Z_uw: float = _coef(-28.6, "kg/m", "body lift and Munk force, heave")
    Z_uq: float = _coef(-5.22, "kg/rad", "added-mass and fin force, heave from pitch rate")
    M_uw: float = _coef(24.0, "kg", "body lift and Munk moment (destabilising), pitch")
    M_uq: float = _coef(-2.0, "kg.m/rad", "added-mass and fin moment, pitch")
    N_uv: float = _coef(-24.0, "kg", "body lift and Munk moment, yaw")
    N_ur: float = _coef(-2.0, "kg.m/rad", "added-mass and fin moment, yaw")
    Y_uudr: float = _coef(9.64, "kg/(m.rad)", "rudder lift force")
    Z_uuds: float = _coef(-9.64, "kg/(m.rad)", "stern-plane lift force")
    M_uuds: float = _coef(-6.15, "kg/rad", "stern-plane moment; k_delta (pitch) = M_uuds "
                          "u_r^2, |M_uuds| >= 1e-6 (the laws divide by it)")
    N_uudr: float = _coef(-6.15, "kg/rad", "rudder moment; k_delta (yaw) = N_uudr u_r^2, "
                          "|N_uudr| >= 1e-6 (the laws divide by it)")
    prop_diameter: float = _coef(0.1397, "m", "propeller diameter (5.5 in), eq. (47)",
                                 positive=True)
    thrust_coefficient: float = _coef(0.1, "", "propeller thrust coefficient K_T, eq. (47)",
                                      "auvlab assumption (not in the paper)", positive=True)
    water_density: float = _coef(1025.0, "kg/m3", "sea-water density rho", "standard value",
                                 positive=True)
    fin_limit: float = setting(20.0 * DEG, unit="rad", low=TINY, high=math.pi / 2,
                               doc="fin deflection limit (20 deg)",
                               source="public REMUS simulators (15-20 deg)")
    max_rpm: float = _coef(1525.0, "rpm", "propeller speed limit",
                           "public REMUS simulators", positive=True)

    def __post_init__(self) -> None:
        validate(self, "vehicle")
        inertia = (self.mass - self.X_udot, self.I_yy - self.M_qdot, self.I_zz - self.N_rdot)
        if min(inertia) <= 0:
            raise ParameterError("vehicle.X_udot/M_qdot/N_rdot", (self.X_udot, self.M_qdot,
                                 self.N_rdot), "added mass that keeps m - X_udot, "
                                 "I_yy - M_qdot and I_zz - N_rdot positive")
        for name in ("M_uuds", "N_uudr"):
            if abs(getattr(self, name)) < MIN_FIN_MOMENT:
                raise ParameterError(f"vehicle.{name}", getattr(self, name),
                                     f"a fin moment coefficient with |x| >= {MIN_FIN_MOMENT} "
                                     "kg/rad (the laws divide by it)")

    @property
    def max_thrust(self) -> float:
        """X_tau at the rpm limit, inverting eq. (47): K_T rho D^4 n^2 (n in rev/s)."""
        n = self.max_rpm / 60.0
        return self.thrust_coefficient * self.water_density * self.prop_diameter**4 * n * n
