# %% [markdown]
# # Lesson 03 — The REMUS 100 model
#
# **What you will learn**
#
# * the kinematics (15), (17) and the decoupled dynamics (18) the controllers are built
#   on (`NominalModel`), and the richer coupled 5-DOF plant the vehicle actually flies
#   (`CoupledPlant`, Prestero 2001);
# * step responses of surge, pitch and yaw;
# * the steady turning radius at a fixed rudder, against the 10 m limit of the planner;
# * what *underactuated* costs: there is no sway or heave force, so sway appears only
#   through coupling — and model (18) has none.

# %%
import math
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from auvlab.params import DEG, Remus100
from auvlab.vehicle.remus100 import CoupledPlant, NominalModel, kinematics

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)

vehicle = Remus100()
nominal = NominalModel.from_vehicle(vehicle, u_rd=1.0)
coupled = CoupledPlant(vehicle)

# %% [markdown]
# ## 1. The two models
#
# The state is the pose $\eta = [\xi, \eta, \zeta, \theta, \psi]$ (depth $\zeta$ positive
# down) and the relative velocities $\nu_r = [u_r, v_r, w_r, q, r]$. The kinematics (15)
# are $\dot\eta = J(\eta)\nu_r + \nu_w$. Model (18) is five decoupled first-order
# channels, e.g.
#
# $$\dot u_r = F_u u_r + F_X X_\tau + d_u,\qquad
#   \dot q = F_q q + F_M M_{HS} + F_M k_\delta \delta_s + d_q,\qquad
#   \dot r = F_r r + F_N k_\delta \delta_r + d_r,$$
#
# with $F_u = (X_u + X_{u|u|}|u_r|)/(m - X_{\dot u})$ and so on. The coupled plant keeps
# Prestero's added-mass coupling, Munk moments, body lift, fin lift forces and rigid-body
# Coriolis terms: everything (18) leaves out is the uncertainty $d$ of (16).
#
# A small fixed-step RK4 integrator for either model at constant actuator settings:

# %%
def simulate_open_loop(plant, X_tau, delta_s, delta_r, duration=40.0, dt=0.02,
                       u0=1.0):
    """Pose and velocities [xi, eta, zeta, theta, psi, u, v, w, q, r] over time."""
    def f(x):
        _, _, _, th, ps, u, v, w, q, r = x
        acc = plant.accelerations(u, v, w, q, r, th, X_tau, delta_s, delta_r)
        return np.array([*kinematics(th, ps, u, v, w, q, r), *acc])

    x = np.array([0.0, 0.0, 5.0, 0.0, 0.0, u0, 0.0, 0.0, 0.0, 0.0])
    out = [x]
    for _ in range(int(round(duration / dt))):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.arange(len(out)) * dt, np.array(out)


X_trim = nominal.trim_thrust(1.0)
print(f"trim thrust at 1 m/s: {X_trim:.3f} N (max {vehicle.max_thrust:.1f} N)")

# %% [markdown]
# ## 2. Step responses
#
# Surge: double the trim thrust. With quadratic drag only, the new speed is
# $\sqrt{2}\ \mathrm{m/s}$. Pitch: a 5° stern-plane step. Yaw: a 5° rudder step.

# %%
t, surge_nom = simulate_open_loop(nominal, 2 * X_trim, 0.0, 0.0)
_, surge_cpl = simulate_open_loop(coupled, 2 * X_trim, 0.0, 0.0)
_, pitch_nom = simulate_open_loop(nominal, X_trim, 5 * DEG, 0.0)
_, pitch_cpl = simulate_open_loop(coupled, X_trim, 5 * DEG, 0.0)
_, yaw_nom = simulate_open_loop(nominal, X_trim, 0.0, 5 * DEG)
_, yaw_cpl = simulate_open_loop(coupled, X_trim, 0.0, 5 * DEG)
print(f"surge after 40 s: nominal {surge_nom[-1, 5]:.3f}, coupled {surge_cpl[-1, 5]:.3f}, "
      f"sqrt(2) = {math.sqrt(2):.3f} m/s")

fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
axes[0].plot(t, surge_nom[:, 5], label="nominal (18)")
axes[0].plot(t, surge_cpl[:, 5], "--", label="coupled")
axes[0].set(title=r"surge $u_r$, thrust $\times 2$", xlabel="t (s)", ylabel="m/s")
axes[1].plot(t, np.degrees(pitch_nom[:, 3]), label="nominal (18)")
axes[1].plot(t, np.degrees(pitch_cpl[:, 3]), "--", label="coupled")
axes[1].set(title=r"pitch $\theta$, $\delta_s = 5°$", xlabel="t (s)", ylabel="deg")
axes[2].plot(t, np.degrees(yaw_nom[:, 9]), label="nominal (18)")
axes[2].plot(t, np.degrees(yaw_cpl[:, 9]), "--", label="coupled")
axes[2].set(title=r"yaw rate $r$, $\delta_r = 5°$", xlabel="t (s)", ylabel="deg/s")
for ax in axes:
    ax.legend()
fig.tight_layout()
fig.savefig(OUT / "03_steps.png", dpi=80)

# %% [markdown]
# The pitch step settles because of the restoring moment $M_{HS} = -z_g G\sin\theta$:
# the centre of gravity hangs 2 cm below the centre of buoyancy. Note the fin moment
# coefficient $k_\delta = M_{uu\delta_s} u_r^2$ is **negative**: a positive stern-plane
# angle pitches the nose down (and a positive rudder turns to port, $r < 0$).
#
# ## 3. Turning radius at a fixed rudder
#
# In a steady turn the radius is $R = U / |r|$ with $U = \sqrt{u_r^2 + v_r^2}$. The
# planner limits the path curvature to $c_{\max} = 0.1\ \mathrm{m^{-1}}$, i.e.
# $R \ge 10$ m: can the vehicle turn that tightly, with margin?

# %%
print(" rudder |  nominal R (m) | coupled R (m)  u_r (m/s)  v_r (m/s)")
for deg in (2.0, 5.0, 10.0, 20.0):
    _, a = simulate_open_loop(nominal, X_trim, 0.0, deg * DEG, duration=60.0)
    _, b = simulate_open_loop(coupled, X_trim, 0.0, deg * DEG, duration=60.0)
    R_a = math.hypot(a[-1, 5], a[-1, 6]) / abs(a[-1, 9])
    R_b = math.hypot(b[-1, 5], b[-1, 6]) / abs(b[-1, 9])
    print(f"  {deg:4.0f}° | {R_a:14.1f} | {R_b:12.1f}  {b[-1, 5]:9.3f}  {b[-1, 6]:9.4f}")

# %% [markdown]
# The nominal model needs about 10° of rudder for a 10 m circle. The coupled vehicle is
# different in kind: even 2° puts it on a 6 m circle, and (try it) 0.05° gives about
# 7 m. Its straight course is **directionally unstable** — the destabilising Munk
# moment $N_{uv}uv$ outweighs the yaw damping — so any small yaw rate grows until the
# vehicle spirals, slowing down on the way (the $X_{vr}vr$ drag at fixed thrust). The
# coupled REMUS needs its closed loop to fly straight at all; the controllers, which
# assume (18), see that instability as part of the uncertainty $d_r$.
#
# For the planner the message is: a 10 m radius is within reach of the 20° fins on
# either model, so the curvature limit $c_{\max} = 0.1$ is one the vehicle can fly.
#
# ## 4. What "underactuated" costs
#
# $\tau = [X_\tau, 0, 0, \delta_s, \delta_r]$: no force acts directly in sway or heave.
# In model (18) the sway equation is $\dot v_r = F_v v_r + d_v$, so with $d_v = 0$ and
# $v_r(0) = 0$ the vehicle *never* slips sideways. In the coupled plant, sway is driven
# by the yaw rate through $Y_{ur}ur$, the rigid-body term $-m u r$ and the rudder's lift
# $Y_{uu\delta_r}u^2\delta_r$:

# %%
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(t, yaw_nom[:, 6], label="nominal (18): $v_r$ stays 0")
ax.plot(t, yaw_cpl[:, 6], "--", label="coupled: sway from coupling")
ax.set(xlabel="t (s)", ylabel=r"$v_r$ (m/s)", title=r"sway during a $\delta_r = 5°$ turn")
ax.legend()
fig.tight_layout()
fig.savefig(OUT / "03_sway.png", dpi=80)
print(f"sway after 40 s: nominal {yaw_nom[-1, 6]:.4f} m/s, coupled {yaw_cpl[-1, 6]:.4f} m/s")

# %% [markdown]
# The vehicle cannot hold a sideways position error with a force: it must *turn*
# towards the path and let the surge speed close the gap. That is why the guidance law
# (lessons 04–05, 08) commands approach angles $\theta_{ed}, \psi_{ed}$ rather than
# forces, and why the path must respect a minimum turning radius.
#
# ## 5. Nominal against coupled: the uncertainty $d$
#
# Along the coupled run, the difference between the true acceleration and the one (18)
# predicts is exactly the lumped uncertainty $d$ the ADSMC's adaptive estimates
# $\hat d_u, \hat d_q, \hat d_r$ must absorb:

# %%
d = []
for x in yaw_cpl[::50]:
    _, _, _, th, _, u, v, w, q, r = x
    true = np.array(coupled.accelerations(u, v, w, q, r, th, X_trim, 0.0, 5 * DEG))
    model = np.array(nominal.accelerations(u, v, w, q, r, th, X_trim, 0.0, 5 * DEG))
    d.append(true - model)
d = np.array(d)
for i, name in enumerate(("d_u", "d_v", "d_w", "d_q", "d_r")):
    print(f"{name}: max |d| = {np.max(np.abs(d[:, i])):.4f}")

# %% [markdown]
# ## Summary
#
# * (18) is a set of decoupled first-order channels, convenient for control design; the
#   coupled plant is what the closed loop actually flies.
# * The fin coefficients are negative and scale with $u_r^2$; the pitch channel has a
#   restoring moment, the yaw channel none.
# * A 10 m turn needs roughly 10° of rudder on (18) and much less on the coupled plant.
# * Sway and heave are not actuated: (18) predicts $v_r = w_r = 0$, the coupled plant
#   shows small non-zero values — the difference is the uncertainty $d$.
