"""The FMU's parameter names are the scenario's TOML paths (issue 12, item 1): walked from
the settings schema and compared, name by name, with the modelDescription.xml of the built
closed-loop FMU as fmpy reads it, so a key of scenario.toml can be set on the FMU as it
is. The documented exceptions (auvlab.settings.limits.fmu_name) are checked as exceptions:
settings the FMU does not take, the waypoints as arrays, the FMU-only variables."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description  # noqa: E402

from auvlab.fmu import build_fmu  # noqa: E402
from auvlab.fmu.build import model_description  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402
from auvlab.fmu.parts import controller_spec, plant_spec  # noqa: E402
from auvlab.fmu.spec import UNITS  # noqa: E402
from auvlab.model.loop import simulate  # noqa: E402
from auvlab.results.trajectory import SIGNAL_INFO  # noqa: E402
from auvlab.settings.scenario import Scenario, scenario_from_mapping, scenario_to_toml  # noqa: E402,E501
from auvlab.settings.schema import iter_settings  # noqa: E402

#: FMU parameters that are no setting (fmu_name's docstring lists them): none of them
#: is named by a TOML path.
FMU_ONLY = {"initial.surge_given", "wave_components.n", "wave_components.amplitude",
            "wave_components.omega", "wave_components.wavenumber", "wave_components.phase",
            "path.n", "path.xi", "path.eta", "path.zeta"}
SETTINGS = list(iter_settings(Scenario))


@pytest.fixture(scope="module")
def variables(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    fmu = build_fmu(closed_loop_spec(), tmp_path_factory.mktemp("names"))
    return {v.name: v for v in read_model_description(str(fmu)).modelVariables}


def _base(name: str) -> str:
    return name.split("[", 1)[0]


def _expected_type(spec: Any) -> str:
    if spec.choices is not None:
        return "Integer"
    return {"bool": "Boolean", "int": "Integer"}.get(spec.kind, "Real")


def test_every_setting_in_the_fmu_is_named_by_its_toml_path(variables: dict[str, Any]) -> None:
    parameters = {n: v for n, v in variables.items() if v.causality == "parameter"}
    bases = {_base(n) for n in parameters}
    in_fmu = 0
    for path, spec, value in SETTINGS:
        if spec.kind == "points":  # path.waypoints = [[xi, eta, zeta], ...]
            assert path == "path.waypoints"
            n = int(parameters["path.n"].start)
            assert n == len(value)
            for i, point in enumerate(value):
                for axis, x in zip(("xi", "eta", "zeta"), point, strict=True):
                    assert float(parameters[f"path.{axis}[{i}]"].start) == x
            continue
        if spec.fmu == "":  # the FMU does not take it: no variable of that name
            assert path not in bases, path
            continue
        in_fmu += 1
        assert path in parameters, f"setting {path} is not an FMU parameter of that name"
        v = parameters[path]
        assert v.type == _expected_type(spec), path
        start: Any = {"Real": float, "Integer": int,
                      "Boolean": lambda s: s in (True, "true")}[v.type](v.start)
        if spec.choices is not None:
            assert start == spec.choices.index(value), path
        elif path == "initial.surge" and value is None:
            assert start == Scenario().run.u_rd  # with initial.surge_given = false
        elif value == math.inf:  # waves.water_depth: 0 encodes deep water
            assert path == "waves.water_depth" and start == 0.0
        else:
            assert start == value, path
        if v.type == "Real":  # the schema's unit, where FMI can declare it
            assert v.unit == (spec.unit if spec.unit in UNITS else None), path
    assert in_fmu >= 90  # run, guidance, gains, vehicle, plant, initial, waves


def test_every_other_fmu_variable_is_documented(variables: dict[str, Any]) -> None:
    paths = {p for p, _, _ in SETTINGS}
    for name, v in variables.items():
        if v.causality == "parameter":
            base = _base(name)
            assert base in paths or base in FMU_ONLY, name
        else:  # outputs: the signals of SIGNAL_INFO, no dot
            assert v.causality == "output" and "." not in name, name
            assert name in SIGNAL_INFO or name in ("path_end", "qp_failures"), name


def test_the_parts_take_the_same_parameters(tmp_path: Path) -> None:
    closed = closed_loop_spec()
    want = [v.name for v in closed.variables if v.causality == "parameter"]
    for spec in (plant_spec(), controller_spec()):
        xml = tmp_path / f"{spec.model_identifier}.xml"
        xml.write_text(model_description(spec, "{00000000-0000-0000-0000-000000000000}",
                                         ("closed_loop.c",)))
        got = [_base(v.name) for v in read_model_description(str(xml)).modelVariables
               if v.causality == "parameter"]
        assert list(dict.fromkeys(got)) == want


def test_a_key_of_scenario_toml_is_set_on_the_fmu_as_it_is(tmp_path: Path) -> None:
    """Every key of a written scenario.toml that the FMU takes (the schema's fmu = ""
    keys left out, and the waypoints, arrays in the FMU) is given to fmpy
    as a start value under its own name; the FMU, built for the default scenario, then
    follows the Python reference of that scenario (LOS-2, T = 0.05 s, a changed gain) to
    round-off."""
    sc = scenario_from_mapping({
        "guidance": {"law": "los", "los": {"lookahead": 15.0}},
        "run": {"guidance_period": 0.05, "substeps": 5, "duration": 2.0},
        "gains": {"k4": 1.5}})
    data = tomllib.loads(scenario_to_toml(sc))

    def flat(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in table.items():
            name = f"{prefix}{key}"
            out.update(flat(value, name + ".") if isinstance(value, dict) else {name: value})
        return out

    specs = {path: spec for path, spec, _ in SETTINGS}
    keys: dict[str, Any] = {}
    for name, value in flat(data).items():
        spec = specs[name]
        if spec.fmu == "" or spec.kind == "points":
            continue  # not in the FMU, or an array there (path.xi[i], ...)
        if spec.choices is not None:
            value = spec.choices.index(value)
        if name == "waves.water_depth" and value == math.inf:
            value = 0.0  # the FMU's deep water
        keys[name] = value
    assert {"guidance.law", "guidance.los.lookahead", "run.guidance_period",
            "gains.k4", "vehicle.mass"} <= set(keys)
    fmu = build_fmu(closed_loop_spec(), tmp_path)
    res = fmpy.simulate_fmu(str(fmu), stop_time=2.0, output_interval=0.05,
                            start_values=keys, output=["xi", "psi", "y_e"])
    ref = simulate(sc)
    assert len(res) == len(ref) == 41
    for name in ("xi", "psi", "y_e"):
        assert max(abs(a - b) for a, b in zip(res[name], ref[name], strict=True)) < 1e-9
