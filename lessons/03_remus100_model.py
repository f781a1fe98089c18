# %% [markdown]
# # Lesson 03 — The REMUS 100 model
#
# **What you will learn**
#
# * the kinematics (15), (17) and the decoupled dynamics (18) the controllers are built
#   on (`NominalModel`), and the richer coupled 5-DOF plant the vehicle actually flies
#   (`CoupledPlant`, Prestero 2001);
# * two model quantities you compute yourself: the **trim thrust** that holds a surge
#   speed, and the **natural frequency and damping** of the linearised pitch channel;
# * step responses of surge, pitch and yaw, and the poles of the linearised pitch
#   dynamics of both models on a pole-zero map (python-control) — why the coupled
#   vehicle's pitch keeps oscillating;
# * the steady turning radius at a fixed rudder, against the 10 m limit of the planner;
# * what *underactuated* costs: there is no sway or heave force, so sway appears only
#   through coupling — and model (18) has none.
#
# **Prerequisites**: lessons 01–02 (the planned path and its curvature limit). Maths:
# first-order ODEs, linearisation about an operating point, the eigenvalues of a 2 x 2
# matrix and the standard second-order form $\ddot\theta + 2\zeta\omega_n\dot\theta +
# \omega_n^2\theta$.
#
# **Estimated time**: 45 minutes (15 of them for the two exercises).

# %%
# %matplotlib inline
import math

import matplotlib.pyplot as plt
import numpy as np

from auvlab.model.vehicle import CoupledPlant, NominalModel, kinematics
from auvlab.settings.scenario import DEG, Remus100
from auvlab.teaching import check, hint  # noqa: F401  (hint: ask for more help)
from auvlab.teaching.diagrams import cascade_diagram
from auvlab.teaching.interactive import Slider, explore
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()
vehicle = Remus100()
nominal = NominalModel.from_vehicle(vehicle, u_rd=1.0)
coupled = CoupledPlant(vehicle)

# %% [markdown]
# This lesson is about the last block of the cascade of the paper's Fig. 1, the vehicle:

# %%
diagram = cascade_diagram(highlight="plant")
save(diagram, "03_cascade")
diagram  # noqa: B018  (a notebook shows the figure)

# %% [markdown]
# ## 1. The two models
#
# The state is the pose $\eta = [\xi, \eta, \zeta, \theta, \psi]^T$ (depth $\zeta$
# positive down, pitch $\theta$, yaw $\psi$, no roll) and the relative velocities
# $\nu_r = [u_r, v_r, w_r, q, r]^T$. The kinematics (15), (17) are
#
# $$\dot\eta = J(\eta)\nu_r + \nu_w,\qquad
#   J_1 = \begin{bmatrix}\cos\psi\cos\theta & -\sin\psi & \cos\psi\sin\theta\\
#   \sin\psi\cos\theta & \cos\psi & \sin\psi\sin\theta\\ -\sin\theta & 0 & \cos\theta
#   \end{bmatrix},\qquad J_2 = \begin{bmatrix}1 & 0\\ 0 & 1/\cos\theta\end{bmatrix},$$
#
# so $\dot\theta = q$ and $\dot\psi = r/\cos\theta$. The dynamics (16),
#
# $$M\dot\nu_r + C(\nu_r)\nu_r + D(\nu_r)\nu_r + g(\eta) = \tau + d,\qquad
#   \tau = [X_\tau, 0, 0, \delta_s, \delta_r]^T,$$
#
# (mass with added mass $M$, Coriolis $C$, damping $D$, restoring $g$, uncertainty $d$)
# are simplified for control design into (18), five decoupled first-order channels,
#
# $$\dot u_r = F_u u_r + F_X X_\tau + d_u,\quad \dot v_r = F_v v_r + d_v,\quad
#   \dot w_r = F_w w_r + d_w,$$
#
# $$\dot q = F_q q + F_M M_{HS} + F_M k_\delta \delta_s + d_q,\qquad
#   \dot r = F_r r + F_N k_\delta \delta_r + d_r,$$
#
# with the restoring moment $M_{HS} = -z_g G\sin\theta$ ($z_g$: centre of gravity below
# the centre of buoyancy, $G$: weight), the fin coefficient $k_\delta = M_{uu\delta_s}u_r^2$
# (stern planes) or $N_{uu\delta_r}u_r^2$ (rudder), and
#
# $$F_u = \frac{X_u + X_{u|u|}|u_r|}{m - X_{\dot u}},\quad F_X = \frac{1}{m - X_{\dot u}},
#   \quad F_q = \frac{M_q + M_{q|q|}|q|}{I_y - M_{\dot q}},\quad F_M = \frac{1}{I_y - M_{\dot q}},
#   \quad F_r = \frac{N_r + N_{|r|r}|r|}{I_z - N_{\dot r}},\quad F_N = \frac{1}{I_z - N_{\dot r}}.$$
#
# (The paper prints $m - X_u$ and $I_y - M_q$ in the denominators; the added masses
# $X_{\dot u}, M_{\dot q}, N_{\dot r}$ are meant.) The REMUS data have no linear damping,
# so the nominal model takes it from the lift terms at the design speed:
# $X_u = 0$, $M_q = M_{uq}u_{rd}$, $N_r = N_{ur}u_{rd}$. The coupled plant keeps Prestero's
# added-mass coupling, Munk moments, body lift, fin lift forces and rigid-body Coriolis
# terms: everything (18) leaves out is the uncertainty $d$ of (16).
#
# **Symbols and attributes.** In the exercises `vehicle` is a `Remus100`; its coefficients
# are attributes named after the symbols:
#
# | symbol | attribute | unit | what it is |
# |---|---|---|---|
# | $m$ | `vehicle.mass` | kg | mass |
# | $G$ | `vehicle.weight` | N | weight |
# | $X_{\dot u}$ | `vehicle.X_udot` | kg | added mass, surge |
# | $X_{u\lvert u\rvert}$ | `vehicle.X_uu` | kg/m | quadratic drag, surge |
# | $X_u$ | — | | not in the REMUS data ($0$ in (18)) |
# | $I_y$ | `vehicle.I_yy` | kg m² | pitch moment of inertia |
# | $M_{\dot q}$ | `vehicle.M_qdot` | kg m²/rad | added inertia, pitch |
# | $M_{uq}$ | `vehicle.M_uq` | kg m/rad | lift moment from pitch rate |
# | $M_{q\lvert q\rvert}$ | `vehicle.M_qq` | kg m²/rad² | quadratic damping, pitch |
# | $z_g$ | `vehicle.z_g` | m | centre of gravity below the centre of buoyancy |
# | $M_{uu\delta_s}$ | `vehicle.M_uuds` | kg/rad | stern-plane moment |
#
# Yaw follows the same pattern: $I_z$, $N_{\dot r}$, $N_{ur}$, $N_{\lvert r\rvert r}$,
# $N_{uu\delta_r}$ are `I_zz`, `N_rdot`, `N_ur`, `N_rr`, `N_uudr`.
#
# ## 2. Trim thrust — Exercise 1
#
# To fly at a constant speed the propeller must cancel the drag: $\dot u_r = 0$.
#
# **Exercise 1.** Write `trim_thrust(vehicle, u)` returning the thrust $X_\tau$ (N) that
# holds the surge speed `u` (m/s) in (18) with $d_u = 0$. `vehicle` is a `Remus100`
# (attributes in the table above). The checker tries several speeds, one of them astern,
# and a second vehicle.

# %%
def trim_thrust(vehicle, u):
    raise NotImplementedError("set the surge acceleration of (18) to zero")


print(check("trim_thrust", trim_thrust))

# %% [markdown]
# A small fixed-step RK4 integrator for either model at constant actuator settings
# (pose from (15), velocities from the model):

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


print(f"maximum thrust of the propeller model: {vehicle.max_thrust:.1f} N")

# %% [markdown]
# ## 3. Step responses
#
# From trim at 1 m/s: surge with the trim thrust doubled (with quadratic drag only, the
# new speed is $\sqrt{2}$ m/s), pitch with a 5° stern-plane step, yaw with a 5° rudder
# step. From here on the lesson takes the trim thrust from the library
# (`NominalModel.trim_thrust`), so it runs whatever your answer to Exercise 1.

# %%
X_trim = nominal.trim_thrust(1.0)  # the library's trim thrust at u_rd = 1 m/s
t, surge_nom = simulate_open_loop(nominal, 2 * X_trim, 0.0, 0.0)
_, surge_cpl = simulate_open_loop(coupled, 2 * X_trim, 0.0, 0.0)
_, pitch_nom = simulate_open_loop(nominal, X_trim, 5 * DEG, 0.0)
_, pitch_cpl = simulate_open_loop(coupled, X_trim, 5 * DEG, 0.0)
_, yaw_nom = simulate_open_loop(nominal, X_trim, 0.0, 5 * DEG)
_, yaw_cpl = simulate_open_loop(coupled, X_trim, 0.0, 5 * DEG)
print(f"surge after 40 s: nominal {surge_nom[-1, 5]:.3f}, coupled {surge_cpl[-1, 5]:.3f}, "
      f"sqrt(2) = {math.sqrt(2):.3f} m/s")

fig, axes = plt.subplots(3, 1, figsize=(8, 9.5), sharex=True)
panels = ((surge_nom[:, 5], surge_cpl[:, 5], r"surge $u_r$ (m/s)",
           r"Surge: trim thrust $\times 2$"),
          (np.degrees(pitch_nom[:, 3]), np.degrees(pitch_cpl[:, 3]), r"pitch $\theta$ (deg)",
           r"Pitch: stern-plane step $\delta_s = 5°$"),
          (np.degrees(yaw_nom[:, 9]), np.degrees(yaw_cpl[:, 9]), r"yaw rate $r$ (deg/s)",
           r"Yaw: rudder step $\delta_r = 5°$"))
for ax, (nom_y, cpl_y, ylabel, title) in zip(axes, panels, strict=True):
    ax.plot(t, nom_y, label="nominal model (18)")
    ax.plot(t, cpl_y, "--", label="coupled plant")
    ax.set(ylabel=ylabel, title=title)
    ax.legend(loc="best")
axes[-1].set_xlabel("time t (s)")
fig.tight_layout()
save(fig, "03_steps")

# %% [markdown]
# What the pitch panel shows, measured over the last 20 s of the run:

# %%
def oscillation(t, y, t_from=20.0):
    """Peak-to-peak and mean period (from upward mean crossings) of y over t >= t_from."""
    seg = y[t >= t_from]
    ts = t[t >= t_from]
    centred = seg - seg.mean()
    up = ts[1:][(centred[:-1] < 0) & (centred[1:] >= 0)]
    period = float(np.mean(np.diff(up))) if up.size > 1 else float("nan")
    return float(seg.max() - seg.min()), period


for name, run in (("nominal", pitch_nom), ("coupled", pitch_cpl)):
    late = np.degrees(run[t >= 20, 3])
    p2p, period = oscillation(t, np.degrees(run[:, 3]))
    verdict = f"oscillating, period {period:4.1f} s" if p2p > 1.0 else "settled"
    print(f"{name:8s}: theta over 20-40 s between {late.min():6.2f} and {late.max():6.2f} "
          f"deg (peak to peak {p2p:5.2f} deg): {verdict}")

# %% [markdown]
# The two models disagree in kind. The nominal pitch (18) overshoots once and then
# **settles** near −5° within about 20 s: the restoring moment $M_{HS} = -z_g G\sin\theta$
# (the centre of gravity hangs 2 cm below the centre of buoyancy) acts as a spring and
# $F_q$ as a light damper. The coupled plant **does not settle**: its pitch keeps
# oscillating between about −5° and −17° (peak to peak about 13°) with a period of about
# 14 s for the whole 40 s.
# Section 4 finds the reason in its linearised dynamics.
#
# Note the fin moment coefficient $k_\delta = M_{uu\delta_s} u_r^2$ is **negative**: a
# positive stern-plane angle pitches the nose down (and a positive rudder turns to
# port, $r < 0$).
#
# ## 4. The pitch mode — Exercise 2
#
# Linearised about level flight ($\theta = q = 0$, $u_r = u_{rd}$), the pitch channel of
# (18) with $\dot\theta = q$ is a second-order system driven by $\delta_s$.
#
# **Exercise 2.** Write `pitch_mode(vehicle, u_rd)` returning the pair
# `(omega_n, zeta)`: the natural frequency (rad/s) and the damping ratio of the
# linearised pitch channel of (18) at the design speed `u_rd` (m/s), in the standard
# form $\ddot\theta + 2\zeta\omega_n\dot\theta + \omega_n^2\theta = (\text{input})$
# (the symbols of (18) and their attribute names are in the table of section 1). The
# checker compares with the eigenvalues of the model at several speeds and on a second
# vehicle.

# %%
def pitch_mode(vehicle, u_rd):
    raise NotImplementedError("linearise the pitch line of (18), then read off the form")


print(check("pitch_mode", pitch_mode))

# %% [markdown]
# The coupled plant's pitch cannot be separated from heave: at speed, a heave velocity
# $w_r$ produces the Munk moment $M_{uw}u_r w_r$ (destabilising, $M_{uw} > 0$) and pitch
# rate produces heave force through $Z_{uq}u_r q$ and the rigid-body term $m u_r q$.
# Linearised by finite differences (`pitch_state_space`, states $(w_r, q, \theta)$ for the
# coupled plant, $(\theta, q)$ for (18); input $\delta_s$, output $\theta$), the poles of
# both models on one pole-zero map, for design speeds from 0.5 to 2 m/s (in a live
# notebook, the slider picks the speed that is highlighted). From here on the lesson
# uses that finite-difference linearisation of the library's models, so it runs whatever
# your answer to Exercise 2:

# %%
from auvlab.teaching.lesson03 import pitch_state_space  # noqa: E402

speeds = np.round(np.arange(0.5, 2.01, 0.25), 2)
poles = {m: {u: np.linalg.eigvals(pitch_state_space(vehicle, u, m).A) for u in speeds}
         for m in ("nominal", "coupled")}


def draw_poles(u_rd=1.0):
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.axvspan(0, 1.2, color="C3", alpha=0.07, label="unstable half-plane")
    for m, marker, color in (("nominal", "x", "C0"), ("coupled", "+", "C1")):
        all_p = np.concatenate(list(poles[m].values()))
        ax.plot(all_p.real, all_p.imag, marker, color=color, alpha=0.35, ms=7,
                label=f"{m}: poles at {speeds[0]}-{speeds[-1]} m/s")
        here = np.linalg.eigvals(pitch_state_space(vehicle, u_rd, m).A)
        ax.plot(here.real, here.imag, marker, color=color, ms=14, mew=2.5,
                label=f"{m}: poles at {u_rd:.2f} m/s")
    zeros = np.asarray(pitch_state_space(vehicle, u_rd, "coupled").zeros())
    ax.plot(zeros.real, zeros.imag, "o", mfc="none", color="C1", ms=9,
            label=f"coupled: zeros at {u_rd:.2f} m/s")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set(xlabel=r"real part (1/s)", ylabel=r"imaginary part (rad/s)",
           title=r"Linearised pitch dynamics, $\delta_s \to \theta$", xlim=(-3.1, 1.2))
    ax.legend(loc="lower left", fontsize=8.5)
    fig.tight_layout()
    return fig


fig = explore(draw_poles, Slider("u_rd", 1.0, 0.5, 2.0, 0.25, "u_rd (m/s)"))
save(fig, "03_pitch_poles")

# %%
lam = poles["coupled"][1.0]
osc = lam[np.abs(lam.imag) > 1e-9]
print("coupled plant at 1 m/s, poles:", np.round(lam, 3))
print(f"oscillatory pair: growth rate {osc[0].real:+.3f} 1/s, "
      f"period 2 pi / {abs(osc[0].imag):.3f} = {2 * np.pi / abs(osc[0].imag):.1f} s")

# %% [markdown]
# On (18) the pitch poles are a lightly damped stable pair at every speed (the damping
# grows with $u_{rd}$ through $M_q = M_{uq}u_{rd}$, the frequency does not change). The
# coupled plant's oscillatory pair is just stable at 0.5 m/s, crosses into the **right**
# half-plane between 0.5 and 0.75 m/s and, above 1.5 m/s, splits into two unstable real
# poles: the Munk moment, which grows with speed, makes level flight unstable in pitch.
# At 1 m/s the predicted period matches the ~14 s measured above. The oscillation does
# not grow without bound because the quadratic damping ($M_{q|q|}$, $Z_{w|w|}$) grows
# with its amplitude: it is held at the amplitude measured above. The closed loop
# (lessons 04–07) has to stabilise this mode; the ADSMC sees everything (18) leaves out
# as the uncertainty $d_q$.
#
# ## 5. Turning radius at a fixed rudder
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
# ## 6. What "underactuated" costs
#
# $\tau = [X_\tau, 0, 0, \delta_s, \delta_r]$: no force acts directly in sway or heave.
# In model (18) the sway equation is $\dot v_r = F_v v_r + d_v$, so with $d_v = 0$ and
# $v_r(0) = 0$ the vehicle *never* slips sideways. In the coupled plant, sway is driven
# by the yaw rate through $Y_{ur}ur$, the rigid-body term $-m u r$ and the rudder's lift
# $Y_{uu\delta_r}u^2\delta_r$:

# %%
fig, ax = plt.subplots()
ax.plot(t, yaw_nom[:, 6], label="nominal model (18): $v_r$ stays 0")
ax.plot(t, yaw_cpl[:, 6], "--", label="coupled plant: sway from coupling")
ax.set(xlabel="time t (s)", ylabel=r"sway velocity $v_r$ (m/s)",
       title=r"Sway during a $\delta_r = 5°$ turn")
ax.legend()
fig.tight_layout()
save(fig, "03_sway")
print(f"sway after 40 s: nominal {yaw_nom[-1, 6]:.4f} m/s, coupled {yaw_cpl[-1, 6]:.4f} m/s")

# %% [markdown]
# The vehicle cannot hold a sideways position error with a force: it must *turn*
# towards the path and let the surge speed close the gap. That is why the guidance law
# (lessons 04–05, 08) commands approach angles $\theta_{ed}, \psi_{ed}$ rather than
# forces, and why the path must respect a minimum turning radius.
#
# ## 7. Nominal against coupled: the uncertainty $d$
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
units = ("m/s^2",) * 3 + ("rad/s^2",) * 2  # d is a difference of accelerations
for i, name in enumerate(("d_u", "d_v", "d_w", "d_q", "d_r")):
    print(f"{name}: max |d| = {np.max(np.abs(d[:, i])):.4f} {units[i]}")

# %% [markdown]
# ## Summary
#
# * (18) is a set of decoupled first-order channels, convenient for control design; the
#   coupled plant is what the closed loop actually flies.
# * Trim (Exercise 1): to hold a speed, the thrust balances the drag in the surge line
#   of (18), ahead and astern.
# * The fin coefficients are negative and scale with $u_r^2$; the pitch channel has a
#   restoring moment, the yaw channel none. Linearised, the pitch channel of (18) is a
#   lightly damped stable second-order system (Exercise 2 reads its frequency and
#   damping off the standard form), and its step response settles.
# * The coupled plant's pitch-heave dynamics has an unstable oscillatory pole pair at
#   cruise speed (Munk moment): its open-loop pitch oscillates for the whole run with the
#   period the poles predict. The closed loop must stabilise it.
# * A 10 m turn needs roughly 10° of rudder on (18) and much less on the coupled plant.
# * Sway and heave are not actuated: (18) predicts $v_r = w_r = 0$, the coupled plant
#   shows small non-zero values — the difference is the uncertainty $d$.
