"""The generated artefacts agree with the schema: the TOML writer -> reader round trip for
every field, docs/parameters.md as its generator writes it now, the FMU's range table;
the Python API refuses bad values with a ParameterError naming the TOML path, accepts
numpy scalars, and bounds the work a setting asks for."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from auvlab.errors import ParameterError
from auvlab.fmu.closed_loop import closed_loop_variables
from auvlab.settings.limits import fmu_name, fmu_ranges
from auvlab.settings.planner import PlannerSettings
from auvlab.settings.scenario import (
    MPCSettings,
    RunSettings,
    Scenario,
    WaveComponentLimits,
    scenario_from_mapping,
    scenario_to_toml,
)
from auvlab.settings.schema import Spec, iter_settings
from auvlab.settings.toml_io import parse_toml
from auvlab.studies.sweep.spec import MetricSettings, SweepSpec, spec_from_mapping

REPO = Path(__file__).resolve().parents[1]
SETTINGS = list(iter_settings(Scenario))


def _nested(path: str, value: Any) -> dict[str, Any]:
    out: Any = value
    for part in reversed(path.split(".")):
        out = {part: out}
    return out


def _other_value(spec: Spec, default: Any) -> Any:
    """A valid value different from the default (relations between fields kept)."""
    if spec.kind == "bool":
        return not default
    if spec.kind == "str":
        return next(c for c in spec.choices if c != default) if spec.choices \
            else 'a "quoted"\nname\\ with\ttabs \u00e9'
    if spec.kind == "int":
        return default + 1
    if spec.kind == "points":
        return tuple((x + 1.0, y, z) for x, y, z in default)
    if default is None or default == math.inf:
        return 0.5 if default is None else 100.0
    v = default * 1.01 if default else 0.01
    return v if spec.high is None or v <= spec.high else default * 0.99


@pytest.mark.parametrize("path", [p for p, _, _ in SETTINGS])
def test_every_field_round_trips_through_toml(path: str) -> None:
    spec, default = next((s, d) for p, s, d in SETTINGS if p == path)
    value = _other_value(spec, default)
    sc = scenario_from_mapping(_nested(path, value))
    text = scenario_to_toml(sc)
    back = scenario_from_mapping(parse_toml(text))
    assert back == sc
    got: Any = back
    for part in path.split("."):
        got = getattr(got, part)
    assert got == value and got != default


def test_the_writer_puts_units_in_comments() -> None:
    text = scenario_to_toml(Scenario())
    assert "T1 = 1.0  # s\n" in text and "lookahead = 5.0  # m\n" in text


def test_the_parameters_page_is_what_the_generator_writes_now() -> None:
    spec = importlib.util.spec_from_file_location(
        "gen_parameters", REPO / "docs" / "scripts" / "gen_parameters.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    committed = (REPO / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert module.render() == committed, "run: python docs/scripts/gen_parameters.py"
    for path, spec_, _ in SETTINGS:  # every setting is on the page with its unit
        assert f"| `{path}` |" in committed
        assert spec_.doc and spec_.source, path


def test_the_fmu_table_is_the_schema() -> None:
    """Every numeric FMU parameter has a range, and every range comes from a setting of
    the schema (the probing of both sides at and beyond each end is in
    tests/test_fmu_ranges.py)."""
    variables = closed_loop_variables(Scenario())
    by_name = {v.name: v for v in variables if v.causality == "parameter"}
    table = fmu_ranges()
    for name, v in by_name.items():
        if name in ("wave_components.n", "path.n") or v.type == "Boolean":
            continue
        assert (v.min, v.max) == table[name], name
    schema_names = {fmu_name(p, s) for p, s, _ in SETTINGS} | {
        fmu_name(p, s) for p, s, _ in iter_settings(WaveComponentLimits, "wave_components")}
    assert set(table) <= schema_names | {"path.xi", "path.eta", "path.zeta"}
    assert set(table) <= set(by_name)


@pytest.mark.parametrize("path", [p for p, s, _ in SETTINGS
                                  if s.kind in ("float", "int") and s.high is not None])
def test_values_past_the_upper_end_are_refused_by_name_with_the_unit(path: str) -> None:
    spec = next(s for p, s, _ in SETTINGS if p == path)
    assert spec.high is not None
    bad = spec.high + 1 if spec.kind == "int" else spec.high * 1.5 + 1.0
    with pytest.raises(ParameterError) as info:
        scenario_from_mapping(_nested(path, bad))
    assert info.value.field == path
    if spec.unit:
        assert f"({spec.unit})" in info.value.allowed


def test_numpy_scalars_are_accepted_and_stored_as_python_numbers() -> None:
    sc = Scenario().with_changes(gains={"k1": np.float32(0.5)}, run={"substeps": np.int64(4)},
                                 guidance={"mpc": {"Nc": np.int64(3),
                                                   "stability_constraints": np.bool_(False)}})
    assert sc.gains.k1 == 0.5 and type(sc.gains.k1) is float
    assert sc.run.substeps == 4 and type(sc.run.substeps) is int
    assert MPCSettings(Np=np.int64(8)).Np == 8
    assert PlannerSettings(c_max=np.float64(0.2)).c_max == 0.2


@pytest.mark.parametrize(("build", "field"), [
    (lambda: RunSettings(stop_at_path_end="no"), "run.stop_at_path_end"),
    (lambda: Scenario(waves="big"), "waves"),
    (lambda: Scenario(name=3), "name"),
    (lambda: RunSettings(substeps=2.0), "run.substeps"),
    (lambda: RunSettings(u_rd="1"), "run.u_rd"),
    (lambda: MPCSettings(Nc=True), "guidance.mpc.Nc"),
    (lambda: Scenario().with_changes(path={"waypoints": 5}), "path.waypoints"),
    (lambda: Scenario().with_changes(path={"waypoints": [[0, 0, 1], [5, 0, -0.1]]}),
     "path.waypoints[1]"),
    (lambda: Scenario().with_changes(path={"waypoints": [[0, 0, 1]]}), "path.waypoints"),
    (lambda: RunSettings(duration=0.05), "run.duration"),
    (lambda: Scenario().with_changes(initial={"zeta": -0.5}), "initial.zeta"),
    (lambda: Scenario().with_changes(waves={"water_depth": 1e-300}), "waves.water_depth"),
    (lambda: Scenario().with_changes(vehicle={"M_uuds": 1e-300}), "vehicle.M_uuds"),
    (lambda: Scenario().with_changes(run=5), "run"),
    (lambda: PlannerSettings().with_changes(n_particle=10), "n_particle"),
    (lambda: PlannerSettings(start=(0.0, -10.0)), "start"),
    (lambda: SweepSpec(axes=5), "axes"),
    (lambda: SweepSpec(axes=(), metrics=3), "metrics"),
    (lambda: MetricSettings(window=3), "metrics.window"),
])
def test_bad_python_values_are_parameter_errors(build: Any, field: str) -> None:
    with pytest.raises(ParameterError) as info:
        build()
    assert info.value.field == field


def test_the_planner_sampling_is_bounded_by_the_memory_budget() -> None:
    # 5 segments / 1e-7 = 5e7 samples per path, x 20 particles x 288 B = 288 GB
    with pytest.raises(ParameterError) as info:
        PlannerSettings(d_omega=1e-7)
    assert info.value.field == "d_omega" and "2 GiB" in info.value.allowed
    PlannerSettings(d_omega=1e-4)  # 5e4 samples x 20 particles: 0.3 GB


def test_the_run_length_and_wave_work_are_bounded() -> None:
    with pytest.raises(ParameterError) as info:  # 1e8 samples of the trajectory
        RunSettings(duration=1e5, guidance_period=1e-3)
    assert info.value.field == "run.duration" and "GiB" in info.value.allowed
    RunSettings(duration=1e5)  # 1e6 samples, 1e7 RK4 steps: inside both budgets
    with pytest.raises(ParameterError) as info:  # 1e8 steps x 2000 components: 16 h
        Scenario().with_changes(run={"duration": 1e5, "substeps": 100},
                                waves={"kind": "irregular", "components": 2000})
    assert info.value.field == "waves.components" and "8 h" in info.value.allowed


def test_the_grid_product_is_bounded_before_any_case_is_built() -> None:
    data = {"sweep": {"design": "grid"},
            "waves": {"height": {"min": 0.5, "max": 1.5, "num": 10000},
                      "period": {"min": 4.0, "max": 8.0, "num": 10000}}}
    with pytest.raises(ParameterError) as info:
        spec_from_mapping(data)
    assert info.value.field == "waves.height.num" and "sweep cases" in info.value.allowed
    data["waves"]["period"]["num"] = 2  # 2e4 points x 3 variants
    assert spec_from_mapping(data).n_settings() == 20000
