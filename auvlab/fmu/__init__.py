"""The closed loop as a portable FMI 2.0 or FMI 3.0 co-simulation FMU written in C.

Layout:

* ``fmu/`` (top level of the repository; installed as ``auvlab.fmu.sources``, found by
  [`sources_dir()`][auvlab.fmu.build.sources_dir]) -- the C sources: ``fmu_core.c`` /
  ``fmu_core.h`` (the version-neutral layer core), ``fmi2_cs.c`` / ``fmi3_cs.c`` (thin
  FMI 2.0 / 3.0 co-simulation adapters onto it), ``model_api.h`` (the narrow layer/core
  interface), the closed-loop core ``closed_loop.c`` with ``closed_loop_parts.h``,
  ``envelope.h`` (the physical envelope of auvlab.model.envelope, shared by both),
  ``boxqp.c`` / ``boxqp.h`` (exact box-QP solver) and ``engine_run.c`` (the ``--engine c``
  entry point).
* [`auvlab.fmu.spec`][auvlab.fmu.spec] -- the variable table (single source of truth of value
  references, names, units, causality, variability, start values).
* [`auvlab.fmu.build`][auvlab.fmu.build] -- modelDescription.xml + model_vars.h from the
  table, compile, zip ([`build_fmu()`][auvlab.fmu.build.build_fmu]).
* [`auvlab.fmu.models`][auvlab.fmu.models] -- the exportable FMUs ([`MODELS`][auvlab.fmu.MODELS]).
* [`auvlab.fmu.cosim`][auvlab.fmu.cosim], [`auvlab.fmu.master`][auvlab.fmu.master] --
  co-simulation with fmpy, against the Python reference and as coupled parts.

See docs/fmu.md.
"""

from auvlab.fmu.build import (
    FMI,
    FmiVersion,
    FMUBuildError,
    build_fmu,
    compile_shared,
    fmi_header_dir,
    model_description,
    sources_dir,
    vars_header,
)
from auvlab.fmu.models import MODELS
from auvlab.fmu.spec import ModelSpec, Scalar, Variable, expand

__all__ = [
    "FMI", "FMUBuildError", "FmiVersion", "MODELS", "ModelSpec", "Scalar", "Variable",
    "build_fmu", "compile_shared", "expand", "fmi_header_dir", "model_description",
    "sources_dir", "vars_header",
]
