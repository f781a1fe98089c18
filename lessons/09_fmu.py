# %% [markdown]
# # Lesson 09 — The closed loop as an FMU
#
# **What you will learn**
#
# * how `auvlab.fmu` exports the whole closed loop (path, plant, waves, virtual target,
#   MPC/LOS, ADSMC) as a self-contained FMI 2.0 co-simulation FMU written in C;
# * how to load it with fmpy, read its model description and co-simulate it;
# * how to compare it, signal by signal, with the Python reference
#   `auvlab.simulation.simulate` — element-wise, with stated tolerances.
#
# The same FMU is built from the command line with `auvlab fmu build`, and
# `auvlab fmu cosim` runs the comparison on all six paper cases.

# %%
import os
import tempfile
import time
from pathlib import Path

import fmpy
import matplotlib.pyplot as plt
from fmpy.validation import validate_fmu

from auvlab.experiments import paper_scenario
from auvlab.fmu.build import build_fmu
from auvlab.fmu.closed_loop import closed_loop_spec
from auvlab.fmu.cosim import compare, run_fmu
from auvlab.simulation import simulate

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)
work = Path(tempfile.mkdtemp(prefix="auvlab_fmu_"))

# %% [markdown]
# ## 1. Build
#
# The variable table (`closed_loop_spec`) generates both the `modelDescription.xml`
# and the C header of value references; the C sources are compiled with the system
# compiler and zipped. Nothing of Python is inside: the FMU runs in any importer.

# %%
t0 = time.perf_counter()
fmu_path = build_fmu(closed_loop_spec(), work)
print(f"built {fmu_path.name} ({fmu_path.stat().st_size / 1024:.0f} kB) in "
      f"{time.perf_counter() - t0:.1f} s")
problems = validate_fmu(str(fmu_path))
print("fmpy.validate_fmu:", problems or "no problems")

# %% [markdown]
# ## 2. Load and inspect with fmpy

# %%
md = fmpy.read_model_description(str(fmu_path))
print(md.fmiVersion, md.modelName, "| co-simulation:", md.coSimulation is not None)
by_causality = {}
for v in md.modelVariables:
    by_causality.setdefault(v.causality, []).append(v)
for causality, vs in by_causality.items():
    print(f"{causality:10s} {len(vs):4d}  e.g. " + ", ".join(v.name for v in vs[:5]))

# %% [markdown]
# ## 3. Co-simulate against the reference
#
# `run_fmu` sets the FMU's parameters from a `Scenario` (waypoints, gains, waves, ...)
# and calls `fmpy.simulate_fmu` with the output interval $T = 0.1$ s; the FMU stops
# itself at the end of the path. A short MPC run in the 1 m wave:

# %%
scenario = paper_scenario("wave_mpc").with_changes(run={"duration": 40.0})
t0 = time.perf_counter()
fmu_traj = run_fmu(fmu_path, scenario)
t_fmu = time.perf_counter() - t0
t0 = time.perf_counter()
ref = simulate(scenario)
t_py = time.perf_counter() - t0
print(f"FMU {len(fmu_traj)} samples in {t_fmu:.2f} s, Python {len(ref)} samples in {t_py:.2f} s")

# %% [markdown]
# ## 4. Compare element-wise
#
# fmpy's own result check is a loose band; here every signal is compared sample by
# sample with the tolerances of `auvlab.fmu.cosim` (the C and Python loops do the same
# operations in the same order, so most signals agree to round-off).

# %%
devs = compare(ref, fmu_traj)
worst = sorted((d for d in devs if d.tolerance is not None),  # qp_time is a timing
               key=lambda d: d.worst, reverse=True)
for d in worst[:8]:
    tol = "-" if d.tolerance is None else f"{d.tolerance:.0e}"
    print(f"{d.name:10s} worst |diff| {d.worst:.2e} at t = {d.time:5.1f} s, "
          f"tolerance {tol}, {'ok' if d.ok else 'FAIL'}")
print("all within tolerance:", all(d.ok for d in devs) and len(ref) == len(fmu_traj))

# %%
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 3.5))
for name in ("y_e", "z_e"):
    ax1.plot(ref.t, ref[name], label=f"{name} Python")
    ax1.plot(fmu_traj.t, fmu_traj[name], "--", label=f"{name} FMU")
ax1.set(xlabel="t (s)", ylabel="m", title="errors: Python and FMU")
ax1.legend()
n = min(len(ref), len(fmu_traj))
ax2.semilogy(ref.t[:n], abs(ref["y_e"][:n] - fmu_traj["y_e"][:n]) + 1e-18, label="y_e")
ax2.semilogy(ref.t[:n], abs(ref["delta_r"][:n] - fmu_traj["delta_r"][:n]) + 1e-18,
             label="delta_r")
ax2.set(xlabel="t (s)", title="|Python - FMU|")
ax2.legend()
fig.tight_layout()
fig.savefig(OUT / "09_fmu_vs_python.png", dpi=80)

# %% [markdown]
# ## Summary
#
# * `build_fmu(closed_loop_spec(), folder)` (or `auvlab fmu build`) writes a portable
#   FMI 2.0 co-simulation FMU of the whole cascade, in C.
# * fmpy reads its model description, validates it and co-simulates it;
#   `auvlab.fmu.cosim.run_fmu` does that for any `Scenario`.
# * Compared element-wise with the Python reference, the FMU reproduces the run within
#   the stated tolerances — the export is checked, not assumed.
