"""The FMUs auvlab exports, each a [`ModelSpec`][auvlab.fmu.spec.ModelSpec] built from a
scenario (the default scenario when None); the keys are the choices of
``auvlab fmu build --part``.

* ``closed-loop``: the paper's whole closed loop (core ``closed_loop.c``, see
  [`auvlab.fmu.closed_loop`][auvlab.fmu.closed_loop]);
* ``plant``, ``controller``: the two halves of it for co-simulation with a master
  ([`auvlab.fmu.parts`][auvlab.fmu.parts]).

The small model that proves the generic FMI layer in the tests (a damped driven
oscillator) is a test fixture: ``tests/fixtures/oscillator.py``.
"""

from __future__ import annotations

from collections.abc import Callable

from auvlab.fmu.closed_loop import closed_loop_spec
from auvlab.fmu.parts import controller_spec, plant_spec
from auvlab.fmu.spec import ModelSpec
from auvlab.settings.scenario import Scenario

#: ``--part`` name -> function of an optional Scenario returning the FMU's table.
MODELS: dict[str, Callable[[Scenario | None], ModelSpec]] = {
    "closed-loop": closed_loop_spec,
    "plant": plant_spec,
    "controller": controller_spec,
}
