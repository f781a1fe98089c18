"""Robustness sweeps: MPC vs LOS over many seas, model uncertainties and gains.

>>> from auvlab.sweep import default_spec, run_sweep, make_backend
>>> spec = default_spec(samples=8, seed=1)                    # doctest: +SKIP
>>> outcome = run_sweep(spec, "results/sweep", backend=make_backend(2))  # doctest: +SKIP

Modules: [`spec`][auvlab.sweep.spec] (definition, TOML), [`cases`][auvlab.sweep.cases]
(samples, case ids), [`worker`][auvlab.sweep.worker] (one case), [`backends`][auvlab.sweep.backends]
(serial, process pool, Dask), [`table`][auvlab.sweep.table] (CSV),
[`engine`][auvlab.sweep.engine] (resumable runs), [`report`][auvlab.sweep.report] (summary,
figures). See docs/sweep.md.
"""

from auvlab.sweep.backends import (
    DaskBackend,
    MissingDependencyError,
    ProcessBackend,
    SerialBackend,
    make_backend,
)
from auvlab.sweep.cases import Case, build_cases, settings
from auvlab.sweep.engine import SweepOutcome, SweepProgress, run_sweep
from auvlab.sweep.report import summary_markdown, write_report
from auvlab.sweep.spec import (
    Axis,
    GuidanceVariant,
    MetricSettings,
    SweepSpec,
    default_spec,
    load_sweep,
    spec_from_mapping,
)
from auvlab.sweep.worker import (
    CaseResult,
    CaseTimeoutError,
    execute_batch,
    execute_case,
    make_evaluator,
    simulate_case,
)

__all__ = [
    "Axis", "Case", "CaseResult", "CaseTimeoutError", "DaskBackend", "GuidanceVariant",
    "MetricSettings",
    "MissingDependencyError", "ProcessBackend", "SerialBackend", "SweepOutcome",
    "SweepProgress", "SweepSpec", "build_cases", "default_spec", "execute_batch", "execute_case",
    "load_sweep", "make_backend", "make_evaluator", "run_sweep", "settings", "simulate_case",
    "spec_from_mapping", "summary_markdown", "write_report",
]
