"""PlannerSettings: the paper's defaults, and bad input stopping with the field's name."""

from __future__ import annotations

import pytest

from auvlab.errors import ParameterError
from auvlab.settings.planner import PlannerSettings, settings_from_mapping, settings_to_mapping
from auvlab.settings.seabed import Seabed


def test_paper_defaults():
    s = PlannerSettings()
    assert (s.n_segments, s.n_particles, s.b1, s.b2) == (5, 20, 2.0, 2.0)
    assert (s.w_max, s.w_min, s.v_max, s.generations, s.stall_limit) == (0.8, 0.5, 1.0, 200, 10)
    assert (s.d_omega, s.c_max) == (0.02, 0.1)
    assert s.start == (0.0, -10.0, 5.0) and s.end == (100.0, -100.0, 5.0)
    assert s.plane == "horizontal" and s.method == "ipso"
    assert s.seabed == Seabed()
    with pytest.raises(AttributeError):
        s.c_max = 0.2  # type: ignore[misc]


@pytest.mark.parametrize(("changes", "field"), [
    ({"start": (40.0, -60.0, 5.0)}, "start"),  # on top of the 14 m hill
    ({"end": (20.0, -20.0, 5.0)}, "end"),  # inside hill 10 (seabed at -1 m there)
    ({"start": (0.0, -10.0, 9.95)}, "start"),  # below the seabed (9.93 m) there
    ({"start": (0.0, -10.0, -1.0), "end": (100.0, -100.0, -1.0)}, "start"),  # in the air
    ({"start": (0.0, -10.0, 5.0, 1.0)}, "start"),
    ({"end": (0.0, -10.0, 5.0)}, "end"),  # same as start
    ({"c_max": 0.0}, "c_max"),
    ({"c_max": -0.1}, "c_max"),
    ({"n_particles": 21}, "n_particles"),  # odd
    ({"n_particles": 2}, "n_particles"),  # too small
    ({"n_particles": 20.0}, "n_particles"),
    ({"n_segments": 1}, "n_segments"),
    ({"w_min": 0.9}, "w_min"),  # > w_max = 0.8
    ({"w_max": 0.0}, "w_max"),
    ({"d_omega": 0.0}, "d_omega"),
    ({"d_omega": -0.02}, "d_omega"),
    ({"d_omega": 0.03}, "d_omega"),  # 1 / 0.03 is not whole
    ({"d_omega": 2.0}, "d_omega"),
    ({"v_max": 0.0}, "v_max"),
    ({"b1": -2.0}, "b1"),
    ({"generations": 0}, "generations"),
    ({"stall_limit": 0}, "stall_limit"),
    ({"method": "ga"}, "method"),
    ({"plane": "diagonal"}, "plane"),
    ({"init": "random"}, "init"),
    ({"pso_inertia": "big"}, "pso_inertia"),
    ({"clearance": -0.5}, "clearance"),
    ({"clearance": 6.0}, "start"),  # start has only 4.93 m of water below it
    ({"end": (100.0, -100.0, 6.0)}, "end"),  # horizontal plane: one depth
    ({"plane": "vertical", "end": (0.0, -100.0, 5.0)}, "end"),
    ({"dense_factor": 0}, "dense_factor"),
    ({"seabed": "flat"}, "seabed"),
])
def test_bad_settings_name_the_field(changes, field):
    with pytest.raises(ParameterError) as exc:
        PlannerSettings(**changes)
    assert exc.value.field == field
    assert field in str(exc.value)


def test_mapping_round_trip_and_unknown_keys():
    s = settings_from_mapping({"method": "pso", "generations": 30, "c_max": 1,
                               "start": [0, -10, 4], "end": [100, -100, 4],
                               "seabed": {"base_depth": 12}})
    assert s.method == "pso" and s.generations == 30 and s.c_max == 1.0
    assert s.start == (0.0, -10.0, 4.0) and s.seabed.base_depth == 12.0
    again = settings_from_mapping(settings_to_mapping(s))
    assert again == s
    with pytest.raises(ParameterError) as exc:
        settings_from_mapping({"n_particle": 10})
    assert exc.value.field == "n_particle"
    with pytest.raises(ParameterError) as exc:
        settings_from_mapping({"seabed": {"height": [1]}})
    assert exc.value.field == "seabed.height"
    with pytest.raises(ParameterError) as exc:
        settings_from_mapping({"seabed": {"H_o": [1, 2]}})
    assert exc.value.field == "seabed.H_o"
