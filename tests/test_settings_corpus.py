"""The bad inputs of issue 13, kept as a regression corpus (tests/corpus/settings/): each
file is one case, its first comment lines name the reader and the field the
ParameterError must name; nothing but a ParameterError may come out."""

from __future__ import annotations

from pathlib import Path

import pytest

from auvlab.errors import ParameterError
from auvlab.settings.planner import settings_from_mapping
from auvlab.settings.scenario import load_scenario
from auvlab.settings.toml_io import read_toml
from auvlab.studies.sweep.spec import load_sweep

CORPUS = sorted((Path(__file__).parent / "corpus" / "settings").glob("*.toml"))


def _header(path: Path) -> dict[str, str]:
    out = {"reader": "scenario"}
    for line in path.read_bytes().split(b"\n"):
        if not line.startswith(b"#"):
            break
        key, _, value = line[1:].decode("ascii").partition(":")
        out[key.strip()] = value.strip()
    return out


def _read(reader: str, path: Path) -> object:
    if reader == "planner":
        return settings_from_mapping(read_toml(path, "--config"))
    if reader == "sweep":
        return load_sweep(path)
    return load_scenario(path)


def test_the_corpus_holds_the_issues_cases() -> None:
    assert len(CORPUS) >= 20


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_each_bad_input_is_a_parameter_error_naming_the_field(path: Path) -> None:
    head = _header(path)
    with pytest.raises(ParameterError) as info:
        _read(head["reader"], path)
    assert info.value.field == head["expect"], str(info.value)
    assert head["expect"] in str(info.value)
