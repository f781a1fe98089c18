"""Serret-Frenet tracking errors of eqs. (20)-(25).

The frame {SF} sits at the virtual target P on the path with its x axis along the path
tangent. With depth positive down, R_1 of (21) is J_1 of (17) transposed at the path
angles (theta_F, psi_F); z_e > 0 means the vehicle is deeper than the path, y_e > 0 that
it is to the right (starboard) of it, x_e > 0 that it is ahead of the target.

The errors are always computed from the geometry (20), never by integrating (24)-(25):
cancelling P_e1^T in (22)-(23) drops terms such as r_F y_e, which the observer (26) and
the adaptive laws then absorb as part of d.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auvlab.model.path import PathPoint


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    w = math.fmod(a + math.pi, 2.0 * math.pi)
    if w <= 0.0:
        w += 2.0 * math.pi
    return w - math.pi


def inertial_to_frenet(theta_F: float, psi_F: float) -> tuple[tuple[float, float, float], ...]:
    """R_1 of eq. (21): rotation from {I} to {SF}."""
    ct, st = math.cos(theta_F), math.sin(theta_F)
    cp, sp = math.cos(psi_F), math.sin(psi_F)
    return (
        (cp * ct, sp * ct, -st),
        (-sp, cp, 0.0),
        (cp * st, sp * st, ct),
    )


@dataclass(frozen=True)
class FrenetErrors:
    """P_e = [x_e, y_e, z_e, theta_e, psi_e] of eq. (20)."""

    x_e: float
    y_e: float
    z_e: float
    theta_e: float
    psi_e: float


def frenet_errors(
    position: tuple[float, float, float], theta: float, psi: float, target: PathPoint,
) -> FrenetErrors:
    """Eq. (20): P_e = R_I^F (P_O - P_P), with psi - psi_F wrapped to (-pi, pi] before the
    cos(theta_F) factor of R_2."""
    dx = position[0] - target.position[0]
    dy = position[1] - target.position[1]
    dz = position[2] - target.position[2]
    ct, st = math.cos(target.theta_F), math.sin(target.theta_F)
    cp, sp = math.cos(target.psi_F), math.sin(target.psi_F)
    x_e = cp * ct * dx + sp * ct * dy - st * dz
    y_e = -sp * dx + cp * dy
    z_e = cp * st * dx + sp * st * dy + ct * dz
    theta_e = theta - target.theta_F
    psi_e = ct * wrap_angle(psi - target.psi_F)
    return FrenetErrors(x_e, y_e, z_e, theta_e, psi_e)


def frame_rates(target: PathPoint, sigma_dot: float) -> tuple[float, float]:
    """(q_F, r_F), the pitch and yaw rates of {SF} in (25), for a target moving at
    d(sigma)/dt: q_F = theta_F', r_F = cos(theta_F) psi_F' (so that (25) holds exactly)."""
    q_F = target.dtheta_dsigma * sigma_dot
    r_F = math.cos(target.theta_F) * target.dpsi_dsigma * sigma_dot
    return q_F, r_F
