"""The virtual target P: disturbance observer (26), speed law (29), path update (30).

The target moves along the spline so as to drive the along-track error x_e to zero.
Two choices the paper leaves open, documented here and in docs/theory.md:

* Observer start. (26) started at d_xp = 0 gives d_hat_x(0) = k_xp x_e(0), a large
  negative "disturbance" when the vehicle starts behind the path start, and the target then
  runs backwards. auvlab starts the observer at d_xp(0) = -k_xp x_e(0), i.e. d_hat_x(0) = 0
  ([`initial_observer_state()`][auvlab.model.virtual_target.initial_observer_state]).
* Direction. The target never runs backwards: u_F is clamped at >= 0, and it stops at
  the end of the path (sigma = N_s). The observer is fed the clamped u_F, so its model of
  x_e' stays exact.

Eq. (29) as printed reads "u_F = u_F cos..."; the first term is u_r cos(psi_e) cos(theta_e).
"""

from __future__ import annotations

from auvlab.model.control.sliding import sign, switching_gain
from auvlab.settings.scenario import ControllerGains


def observer_estimate(d_xp: float, x_e: float, k_xp: float) -> float:
    """d_hat_x = d_xp + k_xp x_e, eq. (26)."""
    return d_xp + k_xp * x_e


def observer_rate(d_xp: float, x_e: float, along_speed: float, u_F: float, k_xp: float,
                  ) -> float:
    """d_xp' = -k_xp d_xp - k_xp (u_r cos(psi_e) cos(theta_e) - u_F + k_xp x_e), eq. (26).

    ``along_speed`` is u_r cos(psi_e) cos(theta_e)."""
    return -k_xp * d_xp - k_xp * (along_speed - u_F + k_xp * x_e)


def initial_observer_state(x_e0: float, k_xp: float) -> float:
    """d_xp(0) that makes d_hat_x(0) = 0."""
    return -k_xp * x_e0


def target_speed(x_e: float, along_speed: float, d_hat_x: float, gains: ControllerGains,
                 allow_reverse: bool = False) -> float:
    """u_F of eq. (29): u_r cos(psi_e) cos(theta_e) + k1 x_e + d_hat_x + eps1 sgn(x_e),
    clamped at >= 0 unless ``allow_reverse``."""
    eps1 = switching_gain(x_e, gains.k2, gains.k3)
    u_F = along_speed + gains.k1 * x_e + d_hat_x + eps1 * sign(x_e)
    return u_F if allow_reverse else max(u_F, 0.0)


def parameter_rate(u_F: float, path_speed: float) -> float:
    """omega' = u_F / sqrt(xi'^2 + eta'^2 + zeta'^2), eq. (30) (path_speed = |p'(omega)|)."""
    return u_F / path_speed
