"""The closed loop as a portable FMI 2.0 co-simulation FMU written in C.

Layout:

* ``fmu/`` -- the C sources (package data): ``fmu_core.c``/``fmu_core.h``
  (the version-neutral layer core), ``fmi2_cs.c``/``fmi3_cs.c`` (thin FMI 2.0/3.0
  co-simulation adapters onto it), ``model_api.h`` (the narrow layer/core interface), model cores
  (``oscillator.c``; the closed loop later), ``boxqp.c``/``boxqp.h`` (exact box-QP solver).
* [`auvlab.fmu.spec`][auvlab.fmu.spec] -- the variable table (single source of truth of value
  references, names, units, causality, variability, start values).
* [`auvlab.fmu.build`][auvlab.fmu.build] -- modelDescription.xml + model_vars.h from the table,
compile,
  zip ([`build_fmu()`][auvlab.fmu.build.build_fmu]).
* [`auvlab.fmu.models`][auvlab.fmu.models] -- the exportable models ([`MODELS`][auvlab.fmu.MODELS]).

See docs/fmu.md.
"""

from auvlab.fmu.build import (
    FMUBuildError,
    build_fmu,
    compile_shared,
    fmi2_header_dir,
    model_description,
    sources_dir,
    vars_header,
)
from auvlab.fmu.models import MODELS, oscillator_spec
from auvlab.fmu.spec import ModelSpec, Scalar, Variable, expand

__all__ = [
    "FMUBuildError", "MODELS", "ModelSpec", "Scalar", "Variable", "build_fmu",
    "compile_shared", "expand", "fmi2_header_dir", "model_description", "oscillator_spec",
    "sources_dir", "vars_header",
]
