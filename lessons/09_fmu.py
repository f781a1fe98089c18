# %% [markdown]
# # Lesson 09 — The closed loop as an FMU
#
# **What you will learn**
#
# * how `auvlab.fmu` exports the whole closed loop (path, plant, waves, virtual target,
#   MPC/LOS, ADSMC) as a self-contained FMI 2.0 co-simulation FMU written in C;
# * how an importer sees it: the variables of its `modelDescription.xml`, their
#   causality, type and start values — you read them with fmpy yourself;
# * the FMI 2.0 co-simulation calling sequence — instantiate, set start values,
#   initialise, `doStep`, read outputs — which you drive by hand through
#   `fmpy.fmi2.FMU2Slave`, checked against the Python reference;
# * how to compare the FMU with `auvlab.model.loop.simulate` signal by signal, with
#   stated tolerances.
#
# **Prerequisites**: lessons 04–08 (the cascade the FMU contains: guidance, ADSMC,
# waves). Python: dictionaries, calling a C library through a wrapper object. No FMI
# knowledge is assumed.
#
# **Estimated time**: 35 minutes (20 of them for the two exercises).
#
# The same FMU is built from the command line with `auvlab fmu build --out <folder>`, and
# `auvlab fmu cosim` runs the comparison on all six paper cases.

# %%
# %matplotlib inline
import time

import fmpy
import matplotlib.pyplot as plt
import numpy as np
from fmpy.validation import validate_fmu

from auvlab.fmu.build import build_fmu
from auvlab.fmu.closed_loop import closed_loop_spec
from auvlab.fmu.cosim import compare, fmu_capacities, run_fmu, start_values
from auvlab.model.loop import simulate
from auvlab.studies.experiments import paper_scenario
from auvlab.teaching import check, hint  # noqa: F401  (hint: ask for more help)
from auvlab.teaching.style import output_dir, save, use_lesson_style

use_lesson_style()

# %% [markdown]
# ## 1. Build (once)
#
# The variable table (`closed_loop_spec`) generates both the `modelDescription.xml`
# and the C header of value references; the C sources are compiled with the system
# compiler and zipped. Nothing of Python is inside: the FMU runs in any importer. The
# lesson builds it once, into its output folder, and every cell below reuses it.

# %%
t0 = time.perf_counter()
fmu_path = build_fmu(closed_loop_spec(), output_dir())
print(f"built {fmu_path.name} ({fmu_path.stat().st_size / 1024:.0f} kB) in "
      f"{time.perf_counter() - t0:.1f} s")
problems = validate_fmu(str(fmu_path))
print("fmpy.validate_fmu:", problems or "no problems")

# %% [markdown]
# ## 2. What an importer sees
#
# `fmpy.read_model_description` parses the XML into Python objects. Every variable has
# a name, a **value reference** (the integer by which the C functions address it), a
# **causality** (`parameter`: set before the run; `output`: read during it), a type
# (`Real`, `Integer`, `Boolean`) and, for parameters, a start value.

# %%
md = fmpy.read_model_description(str(fmu_path))
print(md.fmiVersion, md.modelName, "| co-simulation:", md.coSimulation is not None,
      "| default step", md.defaultExperiment.stepSize, "s")
by_causality = {}
for v in md.modelVariables:
    by_causality.setdefault((v.causality, v.type), []).append(v)
for (causality, kind), vs in sorted(by_causality.items()):
    print(f"{causality:10s} {kind:8s} {len(vs):4d}  e.g. " + ", ".join(v.name for v in vs[:4]))

# %% [markdown]
# **Exercise 1.** Write `parameter_defaults(fmu_path)` returning a dictionary
# `{name: start value}` of **every** parameter of the FMU, each value a Python number of
# its FMI type (`float` for Real, `int` for Integer, `bool` for Boolean). The checker
# reads the XML inside the zip on its own and compares. (Look at the `start` attribute of
# one Boolean and one Integer variable before you start.)

# %%
def parameter_defaults(fmu_path):
    fmu_path = str(fmu_path)
    raise NotImplementedError("one entry per parameter, converted by its type")


print(check("parameter_defaults", parameter_defaults, fmu_path=fmu_path))

# %% [markdown]
# ## 3. Step the FMU by hand — Exercise 2
#
# A co-simulation master talks to the FMU through a handful of C functions; fmpy's
# `FMU2Slave` wraps them one to one. The FMI 2.0 sequence for a run from $t = 0$ with
# communication step $T$ is
#
# $$\texttt{instantiate} \to \texttt{setupExperiment} \to \texttt{set}\langle\text{type}
#   \rangle(\text{start values}) \to \texttt{enterInitializationMode} \to
#   \texttt{exitInitializationMode} \to \texttt{doStep}(kT, T),\ k = 0, 1, \dots \to
#   \texttt{get}\langle\text{type}\rangle \to \texttt{terminate} \to \texttt{freeInstance}.$$
#
# This FMU samples its guidance law every $T$ = `run.guidance_period` (the paper's 0.1 s)
# on its own clock and holds it, whatever the communication step: any `doStep` calls that
# land on $t = nT$ — $n$ steps of $T$, a hundred times more steps of $T/100$, or one
# single step of $nT$ — leave its outputs equal to those of the Python simulator at
# $t = nT$. $T$ is the natural step: one output sample per guidance period, like the
# Python trajectory.
#
# **Exercise 2.** Write `fmu_outputs(fmu_path, start_values, names, t_end)`: run the FMU
# from 0 to `t_end` (s) with the parameters `start_values` (a dict as returned by
# `auvlab.fmu.cosim.start_values(scenario, ...)`: names -> Python values) and return the
# Real outputs `names` at `t_end` as a numpy array. Use `fmpy.extract`, `FMU2Slave`
# (from `fmpy.fmi2`) and the value references of the model description. The checker
# runs an LOS case and an MPC case in waves and compares your outputs with
# `auvlab.model.loop.simulate` at the same time.

# %%
def fmu_outputs(fmu_path, start_values, names, t_end):
    fmu_path = str(fmu_path)
    raise NotImplementedError("instantiate, set the start values, initialise, step, read")


print(check("fmu_outputs", fmu_outputs, fmu_path=fmu_path))

# %% [markdown]
# ## 4. The whole run against the reference
#
# `auvlab.fmu.cosim.run_fmu` does the same through `fmpy.simulate_fmu` for any
# `Scenario` and returns every signal at every $T$; the FMU stops itself at the end of
# the path. A short MPC run in the 1 m wave, the scenario passed as start values:

# %%
scenario = paper_scenario("wave_mpc").with_changes(run={"duration": 40.0})
print("start values set from the scenario:",
      len(start_values(scenario, *fmu_capacities(fmu_path))))
t0 = time.perf_counter()
fmu_traj = run_fmu(fmu_path, scenario)
t_fmu = time.perf_counter() - t0
t0 = time.perf_counter()
ref = simulate(scenario)
t_py = time.perf_counter() - t0
print(f"FMU {len(fmu_traj)} samples in {t_fmu:.2f} s, Python {len(ref)} samples in {t_py:.2f} s")

# %% [markdown]
# ## 5. Compare element-wise
#
# fmpy's own result check is a loose band; here every signal is compared sample by
# sample, $\max_k |x^{\mathrm{Python}}(kT) - x^{\mathrm{FMU}}(kT)| \le \text{tol}_x$, with
# the absolute tolerances of `auvlab.fmu.cosim` ($10^{-6}$ m for positions, $10^{-7}$ rad
# for angles). The C and Python loops follow the same equations step by step, in the same
# order where they can. The C core computes two things in another form: $\cos\psi_F$,
# $\sin\psi_F$, $\cos\theta_F$, $\sin\theta_F$ as the components of the path's unit
# tangent (exact in real arithmetic), and the sums of an irregular sea with its own
# vectorised $\exp$, $\sin$, $\cos$ (each within an ulp). So every signal agrees to
# round-off.

# %%
devs = compare(ref, fmu_traj)
worst = sorted((d for d in devs if d.tolerance is not None),  # qp_time is a timing
               key=lambda d: d.worst, reverse=True)
for d in worst[:8]:
    print(f"{d.name:10s} worst |diff| {d.worst:.2e} at t = {d.time:5.1f} s, "
          f"tolerance {d.tolerance:.0e}, {'ok' if d.ok else 'FAIL'}")
print("all within tolerance:", all(d.ok for d in devs) and len(ref) == len(fmu_traj))

# %%
n = min(len(ref), len(fmu_traj))
fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True)
for name, color in (("y_e", "C0"), ("z_e", "C1")):
    ax1.plot(ref.t, ref[name], color=color, label=f"${name[0]}_e$ Python")
    ax1.plot(fmu_traj.t, fmu_traj[name], "--", color="k", lw=1.0,
             label="FMU (both)" if name == "z_e" else None)
ax1.set(ylabel="tracking error (m)",
        title="Cross-track and vertical errors, wave_mpc: Python (colour) and FMU (dashed)")
ax1.legend(ncol=3)
floor = 1e-18  # so that exact agreement (0) shows on the log axis
ax2.semilogy(ref.t[:n], np.abs(ref["y_e"][:n] - fmu_traj["y_e"][:n]) + floor,
             label=r"$|\Delta y_e|$ (m)")
ax2.semilogy(ref.t[:n], np.abs(ref["theta"][:n] - fmu_traj["theta"][:n]) + floor,
             label=r"$|\Delta\theta|$ (rad)")
ax2.semilogy(ref.t[:n], np.abs(ref["delta_r"][:n] - fmu_traj["delta_r"][:n]) + floor,
             label=r"$|\Delta\delta_r|$ (rad)")
ax2.axhline(1e-6, color="r", lw=1.0, label="position tolerance $10^{-6}$ m")
ax2.set(xlabel="time t (s)", ylabel="|Python − FMU| (m or rad)",
        title="Element-wise difference (values of $10^{-18}$ are exact agreement)")
ax2.legend(ncol=2, fontsize=9)
fig.tight_layout()
save(fig, "09_fmu_vs_python")

# %% [markdown]
# ## Summary
#
# * `build_fmu(closed_loop_spec(), folder)` (or `auvlab fmu build`) writes a portable
#   FMI 2.0 co-simulation FMU of the whole cascade, in C.
# * An importer sees only the model description: value references, causalities, types
#   and start values — stored as text, converted by type (Exercise 1; `bool("false")` is
#   `True`).
# * Driving `FMU2Slave` by hand (Exercise 2): parameters are set after `instantiate` and
#   before initialisation ends, each type with its own setter; then `doStep` calls that
#   land on $t_{end}$, naturally $t_{end}/T$ of them with the guidance period (counted
#   with `round`: in floating point $2.3/0.1 = 22.999\dots$).
# * Compared element-wise with the Python reference, the FMU reproduces the run within
#   the stated tolerances — the export is checked, not assumed.
