"""Robustness sweeps: MPC vs LOS over many seas, model uncertainties and gains.

>>> from auvlab.studies.sweep import default_spec, run_sweep, make_backend
>>> spec = default_spec(samples=8, seed=1)                    # doctest: +SKIP
>>> outcome = run_sweep(spec, "results/sweep", backend=make_backend(2))  # doctest: +SKIP

Modules: [`spec`][auvlab.studies.sweep.spec] (definition, TOML),
[`cases`][auvlab.studies.sweep.cases] (samples, case ids),
[`worker`][auvlab.studies.sweep.worker] (one case),
[`backends`][auvlab.studies.sweep.backends] (serial, process pool, Dask),
[`table`][auvlab.studies.sweep.table] (CSV), [`engine`][auvlab.studies.sweep.engine]
(resumable runs), [`folder`][auvlab.studies.sweep.folder] (lock, temporaries, durable
writes), [`lifetime`][auvlab.studies.sweep.lifetime] (workers die with the sweep),
[`report`][auvlab.studies.sweep.report] (summary, figures). See docs/sweep.md.
"""

from auvlab.studies.sweep.backends import (
    DaskBackend,
    MissingDependencyError,
    NoWorkersError,
    ProcessBackend,
    SchedulerUnreachableError,
    SerialBackend,
    WorkerLostError,
    make_backend,
)
from auvlab.studies.sweep.cases import Case, build_cases, settings
from auvlab.studies.sweep.engine import (
    EngineMismatchError,
    SweepOutcome,
    SweepProgress,
    run_sweep,
)
from auvlab.studies.sweep.folder import FolderLock, OutputWriteError, SweepLockedError
from auvlab.studies.sweep.report import remove_stale_report, summary_markdown, write_report
from auvlab.studies.sweep.spec import (
    Axis,
    GuidanceVariant,
    MetricSettings,
    SweepSpec,
    default_spec,
    load_sweep,
    spec_from_mapping,
)
from auvlab.studies.sweep.worker import (
    CaseResult,
    CaseTimeoutError,
    evaluator_engine,
    execute_batch,
    execute_case,
    make_evaluator,
    simulate_case,
)

__all__ = [
    "Axis", "Case", "CaseResult", "CaseTimeoutError", "DaskBackend", "EngineMismatchError",
    "FolderLock", "GuidanceVariant", "MetricSettings", "MissingDependencyError",
    "NoWorkersError", "OutputWriteError", "ProcessBackend", "SchedulerUnreachableError",
    "SerialBackend", "SweepLockedError", "SweepOutcome", "SweepProgress", "SweepSpec",
    "WorkerLostError", "build_cases", "default_spec", "evaluator_engine", "execute_batch",
    "execute_case", "load_sweep", "make_backend", "make_evaluator", "remove_stale_report",
    "run_sweep", "settings", "simulate_case", "spec_from_mapping", "summary_markdown",
    "write_report",
]
