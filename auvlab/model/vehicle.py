"""REMUS 100 in five degrees of freedom (surge, sway, heave, pitch, yaw), eqs. (15)-(18).

Two models live here:

* [`NominalModel`][auvlab.model.vehicle.NominalModel] is eq. (18): decoupled first-order channels
  ``u_r' = F_u u_r + F_X X_tau + d_u`` ... ``r' = F_r r + F_N k_delta delta_r + d_r``.
  The ADSMC controllers are designed on it, and it is also a plant option
  (``plant.model = "nominal"``: d = 0, the "exact model").
* [`CoupledPlant`][auvlab.model.vehicle.CoupledPlant] is the vehicle the controllers actually
fly: Prestero's 5-DOF
  equations with the rigid-body Coriolis terms of a body whose centre of gravity sits
  z_g below the centre of buoyancy, the added-mass coupling (X_wq, X_vr, Y_rdot, ...),
  body lift and Munk moments (Y_uv, M_uw, N_uv, ...), fin lift forces (Y_uudr, Z_uuds)
  and hydrostatics. Everything it has that (18) has not is the model uncertainty d of
  eq. (16); it is what makes v_r and w_r non-zero, as in the paper's Fig. 3 (n)-(o).
  Roll is not modelled (p = phi = 0), as in the paper.

Both take and return plain floats: the simulator evaluates them four times per RK4 step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from auvlab.settings.scenario import PlantSettings, Remus100

# Below this surge speed the fin effectiveness k_delta = M_uuds u_r^2 is floored, so the
# laws (51), (55), which divide by it, stay bounded; the vehicle never flies this slowly
# in the paper's runs (u_r stays near u_rd = 1 m/s).
MIN_FIN_SPEED = 0.2  # m/s


def body_to_inertial(theta: float, psi: float) -> tuple[tuple[float, float, float], ...]:
    """J_1(eta) of eq. (17): rotation from {B} to {I} for zero roll."""
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (
        (cp * ct, -sp, cp * st),
        (sp * ct, cp, sp * st),
        (-st, 0.0, ct),
    )


def kinematics(
    theta: float, psi: float, u: float, v: float, w: float, q: float, r: float,
    wave: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> tuple[float, float, float, float, float]:
    """eta' = J(eta) nu_r + nu_w, eqs. (15) and (17): rates of (xi, eta, zeta, theta, psi).

    The wave velocity nu_w acts on position only (the paper's nu_w has no angular part);
    the relative velocities nu_r are what the hydrodynamics see.
    """
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    xi_dot = cp * ct * u - sp * v + cp * st * w + wave[0]
    eta_dot = sp * ct * u + cp * v + sp * st * w + wave[1]
    zeta_dot = -st * u + ct * w + wave[2]
    return xi_dot, eta_dot, zeta_dot, q, r / ct


@dataclass(frozen=True)
class NominalModel:
    """Eq. (18) with constant coefficients, the model the ADSMC laws (44)-(55) invert.

    Linear damping: the thesis has none, so the nominal model linearises the speed-
    dependent lift terms at the design speed: Y_v = Y_uv u_rd, Z_w = Z_uw u_rd,
    M_q = M_uq u_rd, N_r = N_ur u_rd; X_u = 0. (18) prints "m - X_u" and "I_y - M_q" where
    the added masses m - X_udot, I_y - M_qdot are meant.
    """

    X_u: float
    X_uu: float
    Y_v: float
    Y_vv: float
    Z_w: float
    Z_ww: float
    M_q: float
    M_qq: float
    N_r: float
    N_rr: float
    surge_mass: float  # m - X_udot
    sway_mass: float  # m - Y_vdot
    heave_mass: float  # m - Z_wdot
    pitch_inertia: float  # I_y - M_qdot
    yaw_inertia: float  # I_z - N_rdot
    z_g_weight: float  # z_g W, M_HS = -z_g W sin(theta)
    M_uuds: float  # k_delta (pitch) = M_uuds u_r^2
    N_uudr: float  # k_delta (yaw) = N_uudr u_r^2

    @classmethod
    def from_vehicle(cls, vehicle: Remus100, u_rd: float) -> NominalModel:
        return cls(
            X_u=0.0, X_uu=vehicle.X_uu,
            Y_v=vehicle.Y_uv * u_rd, Y_vv=vehicle.Y_vv,
            Z_w=vehicle.Z_uw * u_rd, Z_ww=vehicle.Z_ww,
            M_q=vehicle.M_uq * u_rd, M_qq=vehicle.M_qq,
            N_r=vehicle.N_ur * u_rd, N_rr=vehicle.N_rr,
            surge_mass=vehicle.mass - vehicle.X_udot,
            sway_mass=vehicle.mass - vehicle.Y_vdot,
            heave_mass=vehicle.mass - vehicle.Z_wdot,
            pitch_inertia=vehicle.I_yy - vehicle.M_qdot,
            yaw_inertia=vehicle.I_zz - vehicle.N_rdot,
            z_g_weight=vehicle.z_g * vehicle.weight,
            M_uuds=vehicle.M_uuds, N_uudr=vehicle.N_uudr,
        )

    # --- the coefficients of (18) ---------------------------------------------------
    @property
    def F_X(self) -> float:
        return 1.0 / self.surge_mass

    @property
    def F_M(self) -> float:
        return 1.0 / self.pitch_inertia

    @property
    def F_N(self) -> float:
        return 1.0 / self.yaw_inertia

    def F_u(self, u: float) -> float:
        return (self.X_u + self.X_uu * abs(u)) / self.surge_mass

    def F_v(self, v: float) -> float:
        return (self.Y_v + self.Y_vv * abs(v)) / self.sway_mass

    def F_w(self, w: float) -> float:
        return (self.Z_w + self.Z_ww * abs(w)) / self.heave_mass

    def F_q(self, q: float) -> float:
        return (self.M_q + self.M_qq * abs(q)) / self.pitch_inertia

    def F_r(self, r: float) -> float:
        return (self.N_r + self.N_rr * abs(r)) / self.yaw_inertia

    def restoring_moment(self, theta: float) -> float:
        """M_HS = -z_g G sin(theta) of g(eta), eq. (16)."""
        return -self.z_g_weight * math.sin(theta)

    def fin_gain_pitch(self, u: float) -> float:
        """k_delta for the stern planes, M_uuds u_r^2 (floored at MIN_FIN_SPEED)."""
        s = max(abs(u), MIN_FIN_SPEED)
        return self.M_uuds * s * s

    def fin_gain_yaw(self, u: float) -> float:
        """k_delta for the rudder, N_uudr u_r^2 (floored at MIN_FIN_SPEED)."""
        s = max(abs(u), MIN_FIN_SPEED)
        return self.N_uudr * s * s

    def fin_gain_rate_factor(self, u: float) -> float:
        """d(k_delta)/dt = factor * coefficient * u_r'; factor = 2 u_r above the floor."""
        return 2.0 * u if abs(u) > MIN_FIN_SPEED else 0.0

    def trim_thrust(self, u: float) -> float:
        """X_tau that holds surge speed u in (18) with d_u = 0."""
        return -(self.X_u + self.X_uu * abs(u)) * u

    def accelerations(
        self, u: float, v: float, w: float, q: float, r: float, theta: float,
        X_tau: float, delta_s: float, delta_r: float,
    ) -> tuple[float, float, float, float, float]:
        """nu_r' of eq. (18) with d = 0."""
        FM, FN = self.F_M, self.F_N
        return (
            self.F_u(u) * u + self.F_X * X_tau,
            self.F_v(v) * v,
            self.F_w(w) * w,
            self.F_q(q) * q + FM * self.restoring_moment(theta)
            + FM * self.fin_gain_pitch(u) * delta_s,
            self.F_r(r) * r + FN * self.fin_gain_yaw(u) * delta_r,
        )


class CoupledPlant:
    """Prestero's REMUS 100 equations restricted to zero roll (the simulated vehicle).

    Rigid body with the CG at (0, 0, z_g) from the CB (Fossen's rigid-body equations):

    X: m (u' - v r + w q + z_g q')           Y: m (v' + u r + z_g q r)
    Z: m (w' - u q - z_g q^2)                M: I_yy q' + m z_g (u' - v r + w q)
    N: I_zz r'

    Hydrodynamics (added mass moves to the left-hand side as a constant mass matrix;
    ``hydro_scale`` multiplies the damping, lift and fin coefficients):

    X = X_uu u|u| + X_wq w q + X_qq q^2 + X_vr v r + X_rr r^2 - (W - B) sin(theta) + X_tau
    Y = Y_vv v|v| + Y_rr r|r| + Y_uv u v + Y_ur u r + Y_uudr u^2 delta_r
    Z = Z_ww w|w| + Z_qq q|q| + Z_uw u w + Z_uq u q + Z_uuds u^2 delta_s + (W - B) cos(theta)
    M = M_ww w|w| + M_qq q|q| + M_uw u w + M_uq u q + M_uuds u^2 delta_s - z_g W sin(theta)
    N = N_vv v|v| + N_rr r|r| + N_uv u v + N_ur u r + N_uudr u^2 delta_r
    """

    def __init__(self, vehicle: Remus100, settings: PlantSettings | None = None) -> None:
        settings = settings or PlantSettings()
        self.vehicle = vehicle
        self.hydro_scale = settings.hydro_scale
        v = vehicle
        m = v.mass
        mass = np.array([
            [m - v.X_udot, 0.0, 0.0, m * v.z_g, 0.0],
            [0.0, m - v.Y_vdot, 0.0, 0.0, -v.Y_rdot],
            [0.0, 0.0, m - v.Z_wdot, -v.Z_qdot, 0.0],
            [m * v.z_g, 0.0, -v.M_wdot, v.I_yy - v.M_qdot, 0.0],
            [0.0, -v.N_vdot, 0.0, 0.0, v.I_zz - v.N_rdot],
        ])
        self.mass_matrix: NDArray[np.float64] = mass
        self._inv = np.linalg.inv(mass).tolist()
        s = self.hydro_scale
        self._c = {name: getattr(v, name) * s for name in (
            "X_uu", "Y_vv", "Z_ww", "M_qq", "N_rr", "Y_rr", "Z_qq", "M_ww", "N_vv",
            "Y_uv", "Y_ur", "Z_uw", "Z_uq", "M_uw", "M_uq", "N_uv", "N_ur",
            "Y_uudr", "Z_uuds", "M_uuds", "N_uudr")}
        # plain floats for accelerations(), the hot path (4 calls per RK4 step): the same
        # products as forces() evaluates, formed once (m z_g, z_g W and W - B are the
        # first operations of their terms there, so the sums come out bit-identical)
        c = self._c
        self._fast = (
            c["X_uu"], v.X_wq, v.X_qq, v.X_vr, v.X_rr, v.weight - v.buoyancy, m,
            c["Y_vv"], c["Y_rr"], c["Y_uv"], c["Y_ur"], c["Y_uudr"], v.z_g,
            c["Z_ww"], c["Z_qq"], c["Z_uw"], c["Z_uq"], c["Z_uuds"],
            c["M_ww"], c["M_qq"], c["M_uw"], c["M_uq"], c["M_uuds"], v.z_g * v.weight,
            m * v.z_g,
            c["N_vv"], c["N_rr"], c["N_uv"], c["N_ur"], c["N_uudr"],
        )
        self._inv_flat = tuple(x for row in self._inv for x in row)

    def forces(
        self, u: float, v: float, w: float, q: float, r: float, theta: float,
        X_tau: float, delta_s: float, delta_r: float,
    ) -> tuple[float, float, float, float, float]:
        """Right-hand side of M nu' = f: hydrodynamic, hydrostatic, control and the
        rigid-body Coriolis terms moved to the right."""
        c = self._c
        veh = self.vehicle
        m, zg = veh.mass, veh.z_g
        W, B = veh.weight, veh.buoyancy
        st, ct = math.sin(theta), math.cos(theta)
        uu = u * u
        X = (c["X_uu"] * u * abs(u) + veh.X_wq * w * q + veh.X_qq * q * q + veh.X_vr * v * r
             + veh.X_rr * r * r - (W - B) * st + X_tau + m * (v * r - w * q))
        Y = (c["Y_vv"] * v * abs(v) + c["Y_rr"] * r * abs(r) + c["Y_uv"] * u * v
             + c["Y_ur"] * u * r + c["Y_uudr"] * uu * delta_r - m * (u * r + zg * q * r))
        Z = (c["Z_ww"] * w * abs(w) + c["Z_qq"] * q * abs(q) + c["Z_uw"] * u * w
             + c["Z_uq"] * u * q + c["Z_uuds"] * uu * delta_s + (W - B) * ct
             + m * (u * q + zg * q * q))
        M = (c["M_ww"] * w * abs(w) + c["M_qq"] * q * abs(q) + c["M_uw"] * u * w
             + c["M_uq"] * u * q + c["M_uuds"] * uu * delta_s - zg * W * st
             + m * zg * (v * r - w * q))
        N = (c["N_vv"] * v * abs(v) + c["N_rr"] * r * abs(r) + c["N_uv"] * u * v
             + c["N_ur"] * u * r + c["N_uudr"] * uu * delta_r)
        return X, Y, Z, M, N

    def accelerations(
        self, u: float, v: float, w: float, q: float, r: float, theta: float,
        X_tau: float, delta_s: float, delta_r: float,
    ) -> tuple[float, float, float, float, float]:
        """nu_r' = M^-1 f, f = [`forces()`][auvlab.model.vehicle.CoupledPlant.forces].

        The forces are written out here once more with the constants pre-bound (this is
        the simulator's hot path); every sum is evaluated in the same order as in
        ``forces()``, so the result is bit-identical (tests/test_vehicle.py)."""
        (X_uu, X_wq, X_qq, X_vr, X_rr, WB, m, Y_vv, Y_rr, Y_uv, Y_ur, Y_uudr, zg,
         Z_ww, Z_qq, Z_uw, Z_uq, Z_uuds, M_ww, M_qq, M_uw, M_uq, M_uuds, zgW, mzg,
         N_vv, N_rr, N_uv, N_ur, N_uudr) = self._fast
        st, ct = math.sin(theta), math.cos(theta)
        uu = u * u
        au, av, aw, aq, ar = abs(u), abs(v), abs(w), abs(q), abs(r)
        vr_wq = v * r - w * q
        f0 = (X_uu * u * au + X_wq * w * q + X_qq * q * q + X_vr * v * r
              + X_rr * r * r - WB * st + X_tau + m * vr_wq)
        f1 = (Y_vv * v * av + Y_rr * r * ar + Y_uv * u * v
              + Y_ur * u * r + Y_uudr * uu * delta_r - m * (u * r + zg * q * r))
        f2 = (Z_ww * w * aw + Z_qq * q * aq + Z_uw * u * w
              + Z_uq * u * q + Z_uuds * uu * delta_s + WB * ct
              + m * (u * q + zg * q * q))
        f3 = (M_ww * w * aw + M_qq * q * aq + M_uw * u * w
              + M_uq * u * q + M_uuds * uu * delta_s - zgW * st
              + mzg * vr_wq)
        f4 = (N_vv * v * av + N_rr * r * ar + N_uv * u * v
              + N_ur * u * r + N_uudr * uu * delta_r)
        (a00, a01, a02, a03, a04, a10, a11, a12, a13, a14, a20, a21, a22, a23, a24,
         a30, a31, a32, a33, a34, a40, a41, a42, a43, a44) = self._inv_flat
        return (a00 * f0 + a01 * f1 + a02 * f2 + a03 * f3 + a04 * f4,
                a10 * f0 + a11 * f1 + a12 * f2 + a13 * f3 + a14 * f4,
                a20 * f0 + a21 * f1 + a22 * f2 + a23 * f3 + a24 * f4,
                a30 * f0 + a31 * f1 + a32 * f2 + a33 * f3 + a34 * f4,
                a40 * f0 + a41 * f1 + a42 * f2 + a43 * f3 + a44 * f4)


def make_plant(vehicle: Remus100, settings: PlantSettings, u_rd: float,
               ) -> NominalModel | CoupledPlant:
    """The simulated vehicle chosen by ``settings.model``."""
    if settings.model == "nominal":
        model = NominalModel.from_vehicle(vehicle, u_rd)
        k = settings.hydro_scale
        if k == 1.0:
            return model
        scaled = ("X_u", "X_uu", "Y_v", "Y_vv", "Z_w", "Z_ww", "M_q", "M_qq", "N_r", "N_rr",
                  "M_uuds", "N_uudr")
        return replace(model, **{name: getattr(model, name) * k for name in scaled})
    return CoupledPlant(vehicle, settings)


def propeller_speed(X_tau: float, vehicle: Remus100) -> float:
    """n_p of eq. (47) in rpm: sqrt(X_tau / (K_T rho D^4)) rev/s (0 for X_tau <= 0)."""
    if X_tau <= 0.0:
        return 0.0
    denom = vehicle.thrust_coefficient * vehicle.water_density * vehicle.prop_diameter**4
    return 60.0 * math.sqrt(X_tau / denom)
