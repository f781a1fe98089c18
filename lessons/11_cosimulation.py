# %% [markdown]
# # Lesson 11 — Co-simulation: plant and controller as two FMUs
#
# **What you will learn**
#
# * how the closed loop splits into a **plant FMU** (vehicle and waves: fins and thrust
#   in, pose, velocities and accelerations out) and a **controller FMU** (virtual
#   target, guidance, ADSMC: the measured state in, fins and thrust out), both built
#   from the same C core as the monolithic FMU of lesson 09;
# * what a co-simulation master does between the two: the **Jacobi** and
#   **Gauss-Seidel** schemes on a fixed communication step $H$, and why direct
#   feedthrough decides the order;
# * why the coupled result differs from the monolithic one even at the smallest step,
#   how the difference scales with $H$ (first order, derived and measured), and where
#   the coupling **breaks down**;
# * how to put your own controller in place of the controller FMU.
#
# **Prerequisites**: lesson 09 (FMUs through fmpy), lesson 06 (the ADSMC loops and the
# accelerations they measure). Python: classes with two methods.
#
# **Estimated time**: 35 minutes (10 of them for the exercise).
#
# From the command line: `auvlab fmu build --part plant` / `--part controller`, and
# `auvlab fmu cosim --parts --scheme jacobi --step 0.1` prints the table of this lesson.

# %%
# %matplotlib inline
import time

import matplotlib.pyplot as plt
import numpy as np

from auvlab.fmu.cosim import run_fmu
from auvlab.fmu.master import (
    ATTITUDE,
    POSITION,
    FMUController,
    build_parts,
    convergence_order,
    cosimulate,
    deviation,
    with_duration,
)
from auvlab.fmu.parts import ACTUATORS, CONTROLLER_INPUTS, PLANT_OUTPUTS
from auvlab.model.loop import simulate
from auvlab.studies.experiments import paper_scenario
from auvlab.teaching import check, hint  # noqa: F401  (hint: ask for more help)
from auvlab.teaching.style import output_dir, save, use_lesson_style

use_lesson_style()

# %% [markdown]
# ## 1. Three FMUs from one core
#
# The monolithic FMU's derivative is the plant half then the controller half
# (`plant_rates`, `control_rates` in `closed_loop.c`); the part FMUs integrate one half
# each, so no equation exists twice. The scenario is the paper's `wave_mpc` case,
# shortened to 60 s so that the whole lesson runs in well under a minute.

# %%
scenario = with_duration(paper_scenario("wave_mpc"), 60.0)
t0 = time.perf_counter()
fmus = build_parts(scenario, output_dir())
print(f"built {fmus.plant.name}, {fmus.controller.name}, {fmus.closed_loop.name} in "
      f"{time.perf_counter() - t0:.1f} s")
print("plant inputs     :", ", ".join(ACTUATORS))
print("plant outputs    :", ", ".join(PLANT_OUTPUTS))
print("controller inputs:", ", ".join(CONTROLLER_INPUTS))

# %% [markdown]
# ## 2. The master and its two schemes
#
# Let the communication points be $t_n = nH$. Write $y_n$ for the plant's outputs at
# $t_n$ (pose $\eta$, velocities $\nu$ and the accelerations $\dot u_r, \dot q, \dot r$
# that the laws (44)-(55) measure) and $u_n = (\delta_s, \delta_r, X_\tau)$ for the
# controller's outputs, its actuator states. The accelerations depend **directly** on
# the fins and the thrust, $y = g(x_p, u)$ (direct feedthrough); the controller's outputs
# are states and do not depend on its inputs. Between two points each part integrates
# alone with its input **held** (zero-order hold):
#
# $$\text{Jacobi:}\qquad
# x_c(t_{n+1}) = \Phi_c\big(x_c(t_n);\ y_n\big),\qquad
# x_p(t_{n+1}) = \Phi_p\big(x_p(t_n);\ u_n\big),$$
#
# $$\text{Gauss-Seidel:}\qquad
# x_c(t_{n+1}) = \Phi_c\big(x_c(t_n);\ y_n\big),\qquad
# x_p(t_{n+1}) = \Phi_p\big(x_p(t_n);\ u_{n+1}\big),$$
#
# and in both $y_{n+1} = g\big(x_p(t_{n+1}), u_{n+1}\big)$: the master sets the plant's
# inputs to $u_{n+1}$ before reading its outputs, so the feedthrough is resolved at every
# point. The controller goes first because it has no feedthrough: its $u_{n+1}$ is known
# before the plant needs it. In Jacobi both steps use only values of $t_n$ (they could run
# in parallel); in Gauss-Seidel the plant already sees the newest actuator values.
#
# **Why it is not the monolithic result, even for small $H$.** The monolithic FMU
# evaluates the laws at every RK4 stage on the plant's current accelerations. Coupled,
# a held signal $s$ is wrong inside the step by
#
# $$s(t) - s(t_n) = \dot s(t_n)\,(t - t_n) + O(H^2),\qquad t \in [t_n, t_{n+1}],$$
#
# so each step adds a local defect of order $H^2$, and over a fixed horizon $t_f$, with
# $t_f / H$ steps, a stable loop accumulates a global error
#
# $$e(H) = \max_{t_n \le t_f} \lVert p(t_n) - p_H(t_n) \rVert = C\,H + O(H^2).$$
#
# First order in $H$, for both schemes (both hold a signal constant), with different
# constants $C$. At $H = dt$, the internal RK4 step, the laws still see one sample of the
# accelerations per RK4 step instead of four, so $e(dt) \neq 0$: the two are different
# discretisations of the same loop, and only $e(H) \to 0$ as $H \to 0$ is expected.

# %% [markdown]
# ## 3. References: the monolithic FMU and the Python simulator

# %%
t0 = time.perf_counter()
mono = run_fmu(fmus.closed_loop, scenario)
ref = simulate(scenario)
print(f"monolithic FMU and Python reference: {len(mono)} samples each, "
      f"{time.perf_counter() - t0:.1f} s")
print(f"monolithic vs Python, position: "
      f"{max(np.max(np.abs(mono[n] - ref[n])) for n in POSITION):.1e} m")

# %% [markdown]
# ## 4. The coupling error against the communication step
#
# Every $H$ below is a divisor or a multiple of the guidance period $T = 0.1$ s, so the
# coupled samples fall on the monolithic ones and compare element-wise. The guidance law
# itself still fires at $kT$ inside the controller FMU.

# %%
steps = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0]
errors: dict[str, list[float]] = {}
attitude: dict[str, list[float]] = {}
runs = {}
t0 = time.perf_counter()
for scheme in ("jacobi", "gauss-seidel"):
    errors[scheme], attitude[scheme] = [], []
    for H in steps:
        run = cosimulate(fmus.plant, fmus.controller, scenario, H, scheme)
        runs[scheme, H] = run
        errors[scheme].append(deviation(run, mono, POSITION)[0])
        attitude[scheme].append(deviation(run, mono, ATTITUDE)[0])
print(f"{2 * len(steps)} coupled runs in {time.perf_counter() - t0:.1f} s\n")
print(f"{'H (s)':>6s} | {'Jacobi pos (m)':>14s} {'att (rad)':>9s} | "
      f"{'G-S pos (m)':>11s} {'att (rad)':>9s}")
for i, H in enumerate(steps):
    print(f"{H:6.2f} | {errors['jacobi'][i]:14.3e} {attitude['jacobi'][i]:9.2e} | "
          f"{errors['gauss-seidel'][i]:11.3e} {attitude['gauss-seidel'][i]:9.2e}")
py_dev = deviation(runs["jacobi", 0.01], ref, POSITION)[0]
print(f"\nagainst the Python reference (Jacobi, H = 0.01 s): {py_dev:.3e} m — the same as "
      "against the monolithic FMU, which matches Python to round-off")

# %% [markdown]
# The observed order is the slope of $\log e$ against $\log H$ on the small steps:
#
# $$p = \frac{\log e(H_2) - \log e(H_1)}{\log H_2 - \log H_1}\quad(\text{least squares
# over several } H).$$

# %%
small = [i for i, H in enumerate(steps) if H <= 0.1]
for scheme in errors:
    p = convergence_order([steps[i] for i in small], [errors[scheme][i] for i in small])
    print(f"{scheme:12s}: observed order p = {p:.2f} for H <= 0.1 s")

# %% [markdown]
# ## 5. Where it breaks down
#
# On the first-order line the error would be $C H$ with $C$ fitted at the smallest step.
# We call the coupling **broken** at the first $H$ whose error is more than three times
# that prediction *and* larger than a vehicle length (1.6 m): the vehicle then no longer
# follows the path the monolithic loop follows — the error is no longer a small
# discretisation error.

# %%
breakdown = {}
for scheme in errors:
    C = errors[scheme][0] / steps[0]
    broken = [H for H, e in zip(steps, errors[scheme], strict=True)
              if e > 3 * C * H and e > 1.6]
    breakdown[scheme] = broken[0] if broken else None
    print(f"{scheme:12s}: C = {C:.2f} m/s; breaks down at H = {breakdown[scheme]} s")

fig, ax = plt.subplots(figsize=(7, 4.5))
for scheme, marker in (("jacobi", "o"), ("gauss-seidel", "s")):
    ax.loglog(steps, errors[scheme], marker=marker, label=f"{scheme}")
    if breakdown[scheme] is not None:
        ax.axvline(breakdown[scheme], ls=":", color=ax.lines[-1].get_color(),
                   label=f"{scheme} breaks down (H = {breakdown[scheme]} s)")
h_line = np.array([steps[0], steps[-1]])
ax.loglog(h_line, errors["jacobi"][0] / steps[0] * h_line, "k--", lw=1,
          label="first order: C H (Jacobi's C)")
ax.set_xlabel("communication step H (s)")
ax.set_ylabel("largest position deviation from the monolithic FMU (m)")
ax.set_title("Coupling error of plant + controller FMUs, wave_mpc, 60 s")
ax.legend(fontsize=8)
save(fig, "11_coupling_error")
plt.show()

# %% [markdown]
# What the breakdown looks like: the track in the horizontal plane for a small step and
# for the step where the coupling broke down.

# %%
fig, ax = plt.subplots(figsize=(7, 4.5))
ax.plot(mono["xi"], mono["eta"], "k", lw=2, label="monolithic FMU")
ax.plot(runs["jacobi", 0.1].signals["xi"], runs["jacobi", 0.1].signals["eta"], "--",
        label="Jacobi, H = 0.1 s")
bad_H = breakdown["jacobi"] or steps[-1]
ax.plot(runs["jacobi", bad_H].signals["xi"], runs["jacobi", bad_H].signals["eta"], "o-",
        ms=3, label=f"Jacobi, H = {bad_H} s")
ax.set_xlabel(r"$\xi$ (m)")
ax.set_ylabel(r"$\eta$ (m)")
ax.set_title("Horizontal track: a good and a broken coupling step")
ax.legend()
save(fig, "11_tracks")
plt.show()

# %% [markdown]
# Two things the table shows. First, both schemes are first order (p close to 1), with
# different constants. Second, at long steps Gauss-Seidel stays accurate much longer:
# the cycle plant → controller → plant holds a signal twice in Jacobi (the plant uses
# $u_n$, the controller $y_n$) and once in Gauss-Seidel, so the delay in the fast
# actuator loop ($\delta_s \to \dot q \to \dot\delta_s$ in (51)) is halved. The loop
# does not turn numerically unstable here (no non-finite state: the fin limit bounds the
# actuators), but past the breakdown step the guidance and the ADSMC act on samples that
# are seconds old and the vehicle wanders off the path.

# %% [markdown]
# ## 6. Exercise: one Gauss-Seidel step
#
# Write `gauss_seidel_step(plant, controller, t, H, y)` that advances a plant and a
# controller from $t$ to $t + H$ by the Gauss-Seidel scheme above and returns
# `(outputs, u)`: the plant's outputs at $t + H$ (the dict `plant.outputs()` gives) and
# the controller's output at $t + H$. The parts offer
#
# * `controller.step(t, h, measured)` — advance from `t` by `h` with `measured` held;
#   returns the controller's output at `t + h`;
# * `plant.set_inputs(u)`, `plant.do_step(t, h)`, `plant.outputs()`.
#
# The checker runs your step on a small feedthrough system of its own.

# %%
def gauss_seidel_step(plant, controller, t, H, y):
    """One Gauss-Seidel master step; returns (plant outputs at t + H, u at t + H)."""
    raise NotImplementedError("four calls, the last in the return")


print(check("gauss_seidel_step", gauss_seidel_step))

# %% [markdown]
# ## 7. Your own controller in place of the controller FMU
#
# The master accepts any object with `start(t0, measured)` and
# `step(t, h, measured)`, each returning `(delta_s, delta_r, X_tau)`
# (`auvlab.fmu.master.ControllerProtocol`). Here a Python controller wraps the
# controller FMU and adds what a real sensor might: the measured depth `zeta` passes
# through a first-order filter with a 0.5 s time constant. With `tau = 0` it reproduces
# the FMU controller exactly.

# %%
class FilteredDepthController:
    """The controller FMU fed a low-pass filtered depth (time constant tau, s)."""

    def __init__(self, tau):
        self.inner = FMUController(fmus.controller, scenario)
        self.tau = tau
        self.depth = None

    def _filter(self, h, measured):
        m = dict(measured)
        if self.tau > 0:
            self.depth += (1 - np.exp(-h / self.tau)) * (m["zeta"] - self.depth)
            m["zeta"] = self.depth
        return m

    def start(self, t0, measured):
        self.depth = measured["zeta"]
        return self.inner.start(t0, measured)

    def step(self, t, h, measured):
        return self.inner.step(t, h, self._filter(h, measured))


H = 0.1
base = runs["gauss-seidel", H]
for tau in (0.0, 0.5):
    mine = FilteredDepthController(tau)
    try:
        run = cosimulate(fmus.plant, mine, scenario, H, "gauss-seidel")
    finally:
        mine.inner.close()
    diff = max(np.max(np.abs(run.signals[n] - base.signals[n])) for n in POSITION)
    print(f"tau = {tau:3.1f} s: largest position difference from the FMU controller "
          f"{diff:.3e} m")

# %% [markdown]
# ## Summary
#
# * The plant FMU (inputs $\delta_s, \delta_r, X_\tau$) and the controller FMU (inputs
#   the measured pose, velocities and accelerations) are the two halves of the closed
#   loop's derivative, compiled from the same C core.
# * The master holds each coupling signal over the communication step $H$. Jacobi
#   steps both parts on the values of $t_n$; Gauss-Seidel steps the controller first
#   (it has no direct feedthrough) and gives the plant $u_{n+1}$.
# * The coupling error is first order, $e(H) = C H + O(H^2)$ — measured $p \approx 1$
#   for both schemes — and does not vanish at $H = dt$, because the monolithic loop
#   evaluates the laws inside RK4: different discretisations.
# * Past a step of the order of a second the error leaves the first-order line and the
#   vehicle leaves the path; Gauss-Seidel, with one hold delay less in the loop, breaks
#   down later than Jacobi.
# * Any object with `start` and `step` can replace the controller FMU.
