"""The stated budgets of one job (memory, run time), and the bounds derived from them.

A setting that scales memory or run time (planner sampling density, sweep grid sizes,
substeps, wave components, duration / step) is refused before any work when the job it asks
for would exceed one of these budgets; the message names the field and the budget. The
per-item costs were measured on the reference machine (2 cores) and rounded to the safe
side. docs/parameters.md lists these numbers (generated from this module).
"""

from __future__ import annotations

from auvlab.errors import ParameterError

#: Memory one job may use, bytes (2 GiB).
MEMORY_BUDGET = 2 * 1024**3
#: Run time one job may take, s (8 h).
TIME_BUDGET = 8 * 3600.0

#: Bytes per sample of one path in the planner's fitness (position and first and second
#: derivatives, 3 coordinates, float64, and four temporaries of the same size).
BYTES_PER_PATH_SAMPLE = 8 * 3 * 3 * 4
#: Path samples per second a planning run evaluates, dense re-check included (measured
#: 3.0e5 at the defaults and 3.8e5 at d_omega = 0.001).
PATH_SAMPLES_PER_SECOND = 3e5
#: Bytes per logged sample of a closed-loop run (about 60 signals held as Python floats).
BYTES_PER_RUN_SAMPLE = 2048
#: RK4 steps per second of the Python engine (measured ~4.3e3; the C engine is faster).
RK4_STEPS_PER_SECOND = 3.5e3
#: Wave components evaluated per second, RK4 step x component (measured ~3.5e6).
WAVE_TERMS_PER_SECOND = 3.5e6
#: Bytes per case of a sweep (the case, its scenario, its table row; measured ~2.5 kB).
BYTES_PER_SWEEP_CASE = 10_000
#: Bytes of a settings TOML file read at most.
MAX_TOML_BYTES = 16 * 1024**2
#: Deepest nesting of arrays and tables in a settings TOML file.
MAX_TOML_DEPTH = 16
#: Most waypoints of a path (the spline's tridiagonal system and the FMU's arrays).
MAX_WAYPOINTS = 10_000

# Derived bounds (what the checks below compare against).
#: Path samples the planner may hold at once (memory).
MAX_PATH_SAMPLES = MEMORY_BUDGET // BYTES_PER_PATH_SAMPLE
#: Path samples one planning run may evaluate (time).
MAX_PATH_SAMPLE_EVALUATIONS = int(TIME_BUDGET * PATH_SAMPLES_PER_SECOND)
#: Logged samples of one closed-loop run, duration / guidance_period + 1 (memory).
MAX_RUN_SAMPLES = MEMORY_BUDGET // BYTES_PER_RUN_SAMPLE
#: RK4 steps of one run, samples x substeps (time).
MAX_RK4_STEPS = int(TIME_BUDGET * RK4_STEPS_PER_SECOND)
#: Wave-component evaluations of one run, RK4 steps x components (time).
MAX_WAVE_TERMS = int(TIME_BUDGET * WAVE_TERMS_PER_SECOND)
#: Cases of one sweep, grid points (or samples) x guidance variants (memory).
MAX_SWEEP_CASES = MEMORY_BUDGET // BYTES_PER_SWEEP_CASE

_MEMORY = f"the memory budget of {MEMORY_BUDGET / 1024**3:g} GiB"
_TIME = f"the run-time budget of {TIME_BUDGET / 3600:g} h"


def check_budget(field: str, value: object, needed: float, limit: float, what: str,
                 budget: str, detail: str = "") -> None:
    """Raise ParameterError naming ``field`` when ``needed`` (a count of ``what``)
    exceeds ``limit``, the bound derived from ``budget``."""
    if needed > limit:
        more = f" ({detail})" if detail else ""
        raise ParameterError(field, value, f"a value needing at most {limit:.4g} {what} "
                             f"({budget}); this one needs {needed:.4g}{more}")


def check_planner_work(*, d_omega: float, generations: int, particles: int, samples: int,
                       dense_samples: int) -> None:
    """The planner's fitness holds ``particles x samples`` path samples at once (refused
    as ``d_omega``) and its dense re-check ``dense_samples`` (refused as ``dense_factor``);
    a run evaluates ``particles x samples`` per generation (refused as ``generations``)."""
    check_budget("d_omega", d_omega, particles * samples, MAX_PATH_SAMPLES,
                 "path samples held at once", _MEMORY,
                 f"{particles} particles x {samples} samples")
    check_budget("dense_factor", dense_samples, dense_samples, MAX_PATH_SAMPLES,
                 "samples of the dense re-check", _MEMORY)
    check_budget("generations", generations, particles * samples * generations,
                 MAX_PATH_SAMPLE_EVALUATIONS, "path samples evaluated per run", _TIME,
                 f"{generations} generations x {particles} particles x {samples} samples")


def check_run_work(field: str, value: object, *, samples: float, steps: float,
                   wave_components: int = 0) -> None:
    """A closed-loop run logs ``samples`` guidance samples and takes ``steps`` RK4 steps,
    each evaluating ``wave_components`` wave components."""
    check_budget(field, value, samples, MAX_RUN_SAMPLES, "logged samples per run", _MEMORY,
                 "duration / guidance_period + 1")
    check_budget(field, value, steps, MAX_RK4_STEPS, "RK4 steps per run", _TIME,
                 "samples x substeps")
    if wave_components:
        check_budget(field, value, steps * wave_components, MAX_WAVE_TERMS,
                     "wave-component evaluations per run", _TIME,
                     f"{steps:.4g} RK4 steps x {wave_components} components")


def check_sweep_size(field: str, value: object, cases: int, detail: str = "") -> None:
    """A sweep holds all its cases (and their table rows) at once."""
    check_budget(field, value, cases, MAX_SWEEP_CASES, "sweep cases", _MEMORY, detail)
