"""The parameter ranges of the closed-loop FMU (issue 10, item 2; issue 12): the settings
schema gives the min/max of modelDescription.xml (auvlab.settings.limits.fmu_ranges), the
C range checks of closed_loop.c and the Python validation of auvlab.settings.scenario;
checked here parameter by parameter: every value one side refuses the other refuses too,
subnormal gains and coordinates far outside the seabed included.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

fmpy = pytest.importorskip("fmpy")
from fixtures.fmu_slave import LoggedSlave  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

from auvlab.errors import ParameterError  # noqa: E402
from auvlab.fmu import build_fmu  # noqa: E402
from auvlab.fmu.closed_loop import closed_loop_spec  # noqa: E402
from auvlab.fmu.cosim import start_values  # noqa: E402
from auvlab.settings.limits import fmu_name, range_of  # noqa: E402
from auvlab.settings.scenario import Scenario  # noqa: E402
from auvlab.settings.schema import iter_settings  # noqa: E402

#: FMU parameter -> the TOML path of its setting, from the schema (choices excluded: they
#: are strings in Python, 0/1 in the FMU).
_PATHS = {fmu_name(path, spec): path for path, spec, _ in iter_settings(Scenario)
          if spec.choices is None}


def python_accepts(name: str, value: float) -> bool | None:
    """Does auvlab.settings.scenario accept ``value`` for FMU parameter ``name``? None: not a
    field."""
    sc = Scenario()
    sec, _, field = name.partition(".")
    try:
        if name in _PATHS and _PATHS[name] != "path.waypoints":
            change: object = value
            for part in reversed(_PATHS[name].split(".")):
                change = {part: change}
            sc.with_changes(**change)  # type: ignore[arg-type]
        elif sec == "path" and field.startswith(("xi[", "eta[", "zeta[")):
            axis = ("xi", "eta", "zeta").index(field.split("[")[0])
            pts = [list(p) for p in sc.path.waypoints]
            pts[2][axis] = value
            sc.with_changes(path={"waypoints": pts})
        else:
            return None
    except ParameterError:
        return False
    return True


@pytest.fixture(scope="module")
def fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmu(closed_loop_spec(), tmp_path_factory.mktemp("ranges"))


@pytest.fixture(scope="module")
def slave(fmu: Path, tmp_path_factory: pytest.TempPathFactory) -> LoggedSlave:
    s = LoggedSlave(extract(str(fmu), str(tmp_path_factory.mktemp("ranges_x"))))
    yield s
    s.fmu.freeInstance()


def fmu_accepts(slave: LoggedSlave, name: str, value: float) -> bool:
    values = start_values(Scenario(), 16, 64)
    values[name] = value
    slave.fmu.reset()
    slave.messages.clear()
    try:
        slave.initialize(values)
    except FMICallException:
        assert any(name in m for m in slave.errors()), slave.messages
        return False
    return True


def _relation_refuses(name: str, value: float) -> bool:
    """Values inside the declared range that a relation between parameters refuses."""
    return name in ("vehicle.M_uuds", "vehicle.N_uudr") and abs(value) < 1e-6


def _probes(lo: float, hi: float, integer: bool) -> list[float]:
    if integer:
        return [int(lo), int(hi), int(lo) - 1, int(hi) + 1]
    eps = 1e-9
    return [lo, hi, lo - max(abs(lo), 1.0) * eps, hi + max(abs(hi), 1.0) * eps, 0.0,
            5e-324, -5e-324, 1e-7, 1e300, -1e300, math.nan, math.inf]


def test_declared_min_max_are_the_table(fmu: Path, tmp_path: Path) -> None:
    md = read_model_description(str(fmu))
    fmu3 = build_fmu(closed_loop_spec(), tmp_path, fmi_version="3.0")
    md3 = read_model_description(str(fmu3))
    for desc in (md, md3):
        params = [v for v in desc.modelVariables if v.causality == "parameter"]
        ranged = 0
        for v in params:
            base = v.name.split("[")[0]
            rng = range_of(base)
            if rng is None:
                continue
            ranged += 1
            assert float(v.min) == rng[0] and float(v.max) == rng[1], v.name
            assert rng[0] <= float(v.start) <= rng[1]
        # every Real and Integer parameter has a range (Booleans have none)
        numeric = [v for v in params if v.type != "Boolean"]
        assert all(v.min is not None and v.max is not None for v in numeric)
        assert ranged >= 100


def test_python_and_the_fmu_refuse_the_same_values(
        slave: LoggedSlave) -> None:
    md = slave.model_description
    stricter: dict[str, list[float]] = {}
    checked = 0
    for v in md.modelVariables:
        if v.causality != "parameter" or v.type == "Boolean":
            continue
        if v.name.startswith("path.") and not v.name.endswith("[2]"):
            continue  # one waypoint stands for all
        if v.name.startswith("waves."):
            continue  # components derived from the wave settings: no Python field
        lo, hi = float(v.min), float(v.max)
        for value in _probes(lo, hi, v.type == "Integer"):
            py = python_accepts(v.name, value)
            if py is None:
                continue
            checked += 1
            c = fmu_accepts(slave, v.name, value)
            if not py:
                assert not c, (v.name, value)  # the FMU is never looser than Python
            elif not c:
                stricter.setdefault(v.name, []).append(value)
            if lo <= value <= hi and py and not _relation_refuses(v.name, value):
                assert c, (v.name, value)  # inside the declared range the FMU accepts
    assert checked > 500
    # one schema: Python refuses exactly what the FMU refuses
    assert not stricter, sorted(stricter)


@pytest.mark.parametrize("name, value", [("gains.k4", 5e-324), ("initial.xi", 1e300),
                                         ("path.eta[3]", -1e300), ("vehicle.M_uuds", 5e-324),
                                         ("waves.water_depth", 1e-300)])
def test_meaningless_values_are_refused_with_a_message(slave: LoggedSlave, name: str,
                                                       value: float) -> None:
    assert not fmu_accepts(slave, name, value)
    assert any(f"parameter {name} = " in m and "is not allowed" in m for m in slave.errors())
