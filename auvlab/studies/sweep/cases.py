"""Expanding a [`SweepSpec`][auvlab.studies.sweep.spec.SweepSpec] into cases, each a Scenario.

Environments ("settings") come first: the points of a grid, or ``samples`` random draws.
Random draws are reproducible from ``(sweep seed, sample index, parameter name)`` alone --
each parameter of each sample has its own generator -- so sample i is the same whether the
sweep has 10 or 1000 samples, and adding an axis does not change the others' values.
Each setting is then run with every guidance variant (the paired design).

A case is identified by a hash of everything that determines its row: the whole scenario
(every field, as TOML), the metric settings, the package version and a schema number.
Its setting (environment) id is the same hash without the guidance section, so the MPC
and LOS runs of one sea share it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

import auvlab
from auvlab.errors import ParameterError
from auvlab.settings.scenario import GuidanceSettings, Scenario, scenario_to_toml
from auvlab.studies.sweep.spec import Axis, MetricSettings, SweepSpec, apply_values

#: Bump when the meaning of a row changes; old rows then stop matching.
SCHEMA = 1
#: Parameter columns always written (read from each case's scenario).
CORE_PARAMETERS: tuple[str, ...] = (
    "waves.kind", "waves.height", "waves.period", "waves.direction", "waves.seed",
    "plant.hydro_scale", "run.duration",
)
#: Guidance columns (blank when a column does not apply to the case's law).
GUIDANCE_PARAMETERS: tuple[str, ...] = (
    "guidance.law", "guidance.los.lookahead", "guidance.mpc.Delta_L",
)


@dataclass(frozen=True)
class Case:
    """One closed-loop run of the sweep."""

    index: int  # position in the sweep: sample-major, variant-minor
    sample: int  # environment number (random sample or grid point)
    variant: str  # guidance variant label
    case_id: str  # hash of the parameters (stable across runs and machines)
    setting_id: str  # hash of the environment alone (pairs MPC with LOS)
    scenario: Scenario
    metrics: MetricSettings
    parameters: tuple[tuple[str, Any], ...]  # column -> value, in column order

    @property
    def law(self) -> str:
        return self.scenario.guidance.law


def _digest(payload: dict[str, Any], n: int = 16) -> str:
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:n]


def case_hash(scenario: Scenario, metrics: MetricSettings) -> str:
    """Stable id of a case (16 hex digits); the scenario's name does not enter."""
    return _digest({"schema": SCHEMA, "auvlab": auvlab.__version__,
                    "scenario": scenario_to_toml(scenario.with_changes(name="case")),
                    "metrics": metrics.to_dict()})


#: The guidance section a setting's hash is taken with (one shared object, so its TOML
#: text is written once, see auvlab.settings.scenario.scenario_to_toml).
_DEFAULT_GUIDANCE = GuidanceSettings()


def setting_hash(scenario: Scenario, metrics: MetricSettings) -> str:
    """Id of a case's environment: its hash with the guidance section reset."""
    return case_hash(scenario.with_changes(guidance=_DEFAULT_GUIDANCE), metrics)


def _draw(axis: Axis, seed: int, sample: int) -> Any:
    """One random value of ``axis`` for ``sample`` (fixed axes return their value)."""
    if axis.kind == "fixed":
        return axis.values[0]
    rng = np.random.default_rng([seed, sample, zlib.crc32(axis.name.encode())])
    if axis.kind == "choice":
        return axis.values[int(rng.integers(len(axis.values)))]
    lo, hi = axis.values
    if axis.integer:
        return int(rng.integers(lo, hi, endpoint=True))
    return float(rng.uniform(lo, hi))


def settings(spec: SweepSpec) -> list[dict[str, Any]]:
    """The environments of the sweep as ``{dotted field: value}``, in sweep order."""
    if spec.design == "random":
        return [{a.name: _draw(a, spec.seed, i) for a in spec.axes}
                for i in range(spec.samples)]
    names = [a.name for a in spec.axes]
    grids = [a.grid_values() for a in spec.axes]
    return [dict(zip(names, point, strict=True)) for point in itertools.product(*grids)]


def _value(scenario: Scenario, dotted: str) -> Any:
    obj: Any = scenario
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def parameter_columns(spec: SweepSpec) -> tuple[str, ...]:
    """Parameter columns of the table: the core ones, every other axis, the guidance ones
    and every setting a variant overrides."""
    cols = list(CORE_PARAMETERS)
    cols += [a.name for a in spec.axes if a.name not in cols]
    cols += list(GUIDANCE_PARAMETERS)
    for v in spec.variants:
        cols += [f"guidance.{v.law}.{k}" for k, _ in v.settings
                 if f"guidance.{v.law}.{k}" not in cols]
    return tuple(cols)


def build_cases(spec: SweepSpec) -> list[Case]:
    """Every case of the sweep, validated (ParameterError before any run starts).

    Raises ParameterError if two cases would be identical (e.g. a random sweep with
    nothing varied): their rows could not be told apart.
    """
    cols = parameter_columns(spec)
    cases: list[Case] = []
    seen: dict[str, int] = {}
    for sample, values in enumerate(settings(spec)):
        env = apply_values(spec.base, values)
        for variant in spec.variants:
            sc = variant.apply(env)
            cid = case_hash(sc, spec.metrics)
            if cid in seen:
                raise ParameterError("sweep", f"cases {seen[cid]} and {len(cases)} are equal",
                                     "distinct cases: vary at least one parameter or use "
                                     "fewer samples / distinct grid values")
            seen[cid] = len(cases)
            sid = setting_hash(sc, spec.metrics)
            params = []
            for c in cols:
                applies = not c.startswith("guidance.") or c == "guidance.law" or \
                    c.startswith(f"guidance.{variant.law}.")
                params.append((c, _value(sc, c) if applies else None))
            cases.append(Case(len(cases), sample, variant.label, cid, sid,
                              sc.with_changes(name=f"sweep-{sample}-{variant.label}"),
                              spec.metrics, tuple(params)))
    return cases
