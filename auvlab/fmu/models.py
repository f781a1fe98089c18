"""The models auvlab can export as FMUs, each a [`ModelSpec`][auvlab.fmu.spec.ModelSpec].

``closed_loop``: the paper's closed loop (core ``closed_loop.c``, see
[`auvlab.fmu.closed_loop`][auvlab.fmu.closed_loop]), for the default scenario unless one is given.

``oscillator``: a damped, driven mass-spring oscillator (core ``oscillator.c``), the small
model that proves the generic FMI layer in the tests.
"""

from __future__ import annotations

from collections.abc import Callable

from auvlab.fmu.closed_loop import closed_loop_spec
from auvlab.fmu.spec import ModelSpec, Variable


def oscillator_spec(h: float = 0.01, stop_time: float = 10.0) -> ModelSpec:
    """The test oscillator m x'' + c x' + k x = F_in + F_amp sin(omega t), RK4."""
    par = "parameter"
    return ModelSpec(
        model_identifier="auvlab_oscillator",
        description="Damped driven oscillator (auvlab FMI layer test model)",
        core_sources=("oscillator.c",),
        start_time=0.0,
        stop_time=stop_time,
        step_size=h,
        variables=(
            Variable("m", causality=par, variability="fixed", start=1.0, unit="kg",
                     description="mass"),
            Variable("c", causality=par, variability="fixed", start=0.4, unit="N.s/m",
                     description="damping coefficient"),
            Variable("k", causality=par, variability="fixed", start=4.0, unit="N/m",
                     description="spring stiffness"),
            Variable("x0", causality=par, variability="fixed", start=1.0, unit="m",
                     description="initial position"),
            Variable("v0", causality=par, variability="fixed", start=0.0, unit="m/s",
                     description="initial velocity"),
            Variable("F_amp", causality=par, variability="fixed", start=0.5, unit="N",
                     description="amplitude of the sinusoidal drive"),
            Variable("omega", causality=par, variability="fixed", start=1.3, unit="rad/s",
                     description="angular frequency of the drive"),
            Variable("h", causality=par, variability="fixed", start=h, unit="s",
                     description="internal step (communication steps must be multiples)"),
            Variable("n_sub", type="Integer", causality=par, variability="fixed", start=2,
                     description="RK4 substeps per internal step"),
            Variable("use_input", type="Boolean", causality=par, variability="fixed",
                     start=True, description="add the input force F_in"),
            Variable("F_in", causality="input", variability="continuous", start=0.0,
                     unit="N", description="external force (held over a step)"),
            Variable("x", unit="m", description="position"),
            Variable("v", unit="m/s", description="velocity"),
            Variable("energy", unit="J", description="mechanical energy"),
            Variable("steps", type="Integer", variability="discrete",
                     description="internal steps taken"),
        ),
    )


#: Name -> function returning the spec with default settings.
MODELS: dict[str, Callable[[], ModelSpec]] = {
    "closed_loop": closed_loop_spec,
    "oscillator": oscillator_spec,
}
