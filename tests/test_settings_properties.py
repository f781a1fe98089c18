"""Property tests over the settings schema and the TOML reader (issue 13, item 4), with a
bounded number of examples: random valid settings construct and round-trip through TOML;
random out-of-range or wrongly typed values are refused with a ParameterError naming their
TOML path; random documents never raise anything but ParameterError."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvlab.errors import ParameterError
from auvlab.settings.planner import PlannerSettings, settings_from_mapping
from auvlab.settings.scenario import (
    ControllerGains,
    GuidanceSettings,
    InitialState,
    LOSSettings,
    MPCSettings,
    PathSettings,
    PlantSettings,
    Remus100,
    RunSettings,
    Scenario,
    WaveSettings,
    scenario_from_mapping,
    scenario_to_toml,
)
from auvlab.settings.schema import Spec, iter_settings
from auvlab.settings.toml_io import parse_toml
from auvlab.studies.sweep.spec import MetricSettings, SweepHeader, spec_from_mapping

#: Examples per property (60 keeps the file at a few seconds; raise it for a soak run).
EXAMPLES = int(os.environ.get("AUVLAB_PROPERTY_EXAMPLES", "60"))
FAST = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])
SCALARS = [(p, s, d) for p, s, d in iter_settings(Scenario)
           if s.kind in ("float", "int", "bool", "str")]


def _nested(path: str, value: Any) -> dict[str, Any]:
    out: Any = value
    for part in reversed(path.split(".")):
        out = {part: out}
    return out


def _valid(spec: Spec) -> st.SearchStrategy[Any]:
    if spec.kind == "bool":
        return st.booleans()
    if spec.kind == "str":
        return st.sampled_from(spec.choices) if spec.choices else st.text(max_size=40)
    lo = spec.low if spec.low is not None else -1e6
    hi = spec.high if spec.high is not None else 1e9
    if spec.kind == "int":
        return st.integers(int(lo), int(hi))
    return st.floats(lo, hi, exclude_min=spec.low_open, exclude_max=spec.high_open,
                     allow_nan=False)


def _invalid(spec: Spec) -> st.SearchStrategy[Any]:
    wrong_type = st.one_of(st.lists(st.integers(), max_size=2),
                           st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
    if spec.kind == "bool":
        return st.one_of(wrong_type, st.integers(), st.text(max_size=4))
    if spec.kind == "str":
        bad = st.text(max_size=10).filter(lambda s: s not in (spec.choices or ()))
        return st.one_of(wrong_type, st.integers(), bad if spec.choices else st.floats())
    outside: list[st.SearchStrategy[Any]] = [wrong_type, st.text(max_size=4), st.booleans(),
                                             st.just(math.nan)]
    if spec.high is not None:
        outside.append(st.floats(min_value=spec.high, exclude_min=not spec.high_open,
                                 allow_nan=False).filter(lambda v: v != math.inf
                                                         or not spec.allow_inf))
    if spec.low is not None:
        outside.append(st.floats(max_value=spec.low, exclude_max=not spec.low_open,
                                 allow_nan=False))
    if spec.kind == "int":
        outside.append(st.floats(allow_nan=False))
    return st.one_of(outside)


@st.composite
def one_valid_change(draw: st.DrawFn) -> tuple[str, Any]:
    path, spec, _ = draw(st.sampled_from(SCALARS))
    return path, draw(_valid(spec))


@st.composite
def one_invalid_change(draw: st.DrawFn) -> tuple[str, Any]:
    path, spec, _ = draw(st.sampled_from(SCALARS))
    return path, draw(_invalid(spec))


@FAST
@given(st.lists(one_valid_change(), min_size=1, max_size=4))
def test_random_valid_settings_build_or_are_refused_by_a_relation_and_round_trip(
        changes: list[tuple[str, Any]]) -> None:
    sc = Scenario()
    for path, value in changes:
        with contextlib.suppress(ParameterError):  # a relation or a budget may refuse it
            sc = scenario_from_mapping(_nested(path, value), sc)
    assert scenario_from_mapping(parse_toml(scenario_to_toml(sc))) == sc


@FAST
@given(one_invalid_change())
def test_random_invalid_values_are_refused_by_their_path(change: tuple[str, Any]) -> None:
    path, value = change
    try:
        scenario_from_mapping(_nested(path, value))
    except ParameterError as exc:
        assert exc.field == path, (exc.field, path, value)
    else:
        raise AssertionError(f"{path} = {value!r} was accepted")


toml_values = st.recursive(
    st.one_of(st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=False),
              st.text(max_size=8)),
    lambda children: st.one_of(st.lists(children, max_size=3),
                               st.dictionaries(st.text(max_size=12), children, max_size=3)),
    max_leaves=12)
SECTION_KEYS = st.sampled_from(["name", "vehicle", "plant", "initial", "gains", "guidance",
                                "waves", "path", "run", "mpc", "sweep", "metrics", "d_omega",
                                "seabed", "start"])
INNER_KEYS = st.sampled_from(["T1", "Nc", "kind", "height", "waypoints", "duration",
                              "design", "num", "mpc", "lookahead", "base", "window", "k1",
                              "zeta", "model"])
documents = st.dictionaries(
    SECTION_KEYS, st.one_of(toml_values, st.dictionaries(INNER_KEYS, toml_values, max_size=3)),
    max_size=4)


@FAST
@given(documents)
def test_random_documents_give_a_result_or_a_parameter_error(doc: dict[str, Any]) -> None:
    for read in (scenario_from_mapping, settings_from_mapping, spec_from_mapping):
        with contextlib.suppress(ParameterError):
            read(doc)


@FAST
@given(st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_random_bytes_are_toml_or_a_parameter_error(raw: bytes) -> None:
    try:
        data = parse_toml(raw, "--config")
    except ParameterError as exc:
        assert exc.field == "--config"
        return
    with contextlib.suppress(ParameterError):
        scenario_from_mapping(data)


@FAST
@given(st.text(max_size=60))
def test_any_name_is_written_as_valid_toml(name: str) -> None:
    try:
        sc = Scenario(name=name)
    except ParameterError as exc:  # lone surrogates cannot be UTF-8
        assert exc.field == "name"
        return
    assert scenario_from_mapping(parse_toml(scenario_to_toml(sc))).name == name


ANY_VALUE = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=6),
    st.lists(st.floats(-100, 100), max_size=4), st.tuples(st.floats(), st.floats(),
                                                           st.floats()),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.floats(-1e3, 1e3).map(np.float32), st.integers(-10, 10**4).map(np.int64),
    st.booleans().map(np.bool_))
CLASSES = [PlantSettings, InitialState, ControllerGains, MPCSettings, LOSSettings,
           GuidanceSettings, WaveSettings, PathSettings, RunSettings, Scenario, Remus100,
           PlannerSettings, MetricSettings, SweepHeader]


@st.composite
def constructor_call(draw: st.DrawFn) -> tuple[type, dict[str, Any]]:
    cls = draw(st.sampled_from(CLASSES))
    names = [f.name for f in dataclasses.fields(cls)]
    keys = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
    return cls, {k: draw(ANY_VALUE) for k in keys}


@FAST
@given(constructor_call())
def test_any_python_value_gives_a_settings_object_or_a_parameter_error(
        call: tuple[type, dict[str, Any]]) -> None:
    cls, kwargs = call
    with contextlib.suppress(ParameterError):
        cls(**kwargs)
