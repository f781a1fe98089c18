"""Settings: bad input stops before any work with an error naming the field; TOML round trip."""

import math

import pytest

from auvlab.errors import ParameterError
from auvlab.settings.scenario import (
    ControllerGains,
    MPCSettings,
    PathSettings,
    RunSettings,
    Scenario,
    WaveSettings,
    load_scenario,
    scenario_from_mapping,
    scenario_to_toml,
)


def _raises(field, fn, *args, **kwargs):
    with pytest.raises(ParameterError) as info:
        fn(*args, **kwargs)
    assert info.value.field == field
    assert field in str(info.value)
    return info.value


def test_control_horizon_longer_than_prediction_horizon_is_rejected():
    err = _raises("guidance.mpc.Nc", MPCSettings, Nc=7, Np=6)
    assert "Np = 6" in err.allowed


@pytest.mark.parametrize("name", ["T1", "T2"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan])
def test_time_constants_must_be_positive(name, value):
    _raises(f"guidance.mpc.{name}", MPCSettings, **{name: value})


def test_nan_waypoint_is_rejected():
    _raises("path.waypoints[1]", PathSettings, waypoints=((0, 0, 5), (1, math.nan, 5)))


def test_repeated_waypoint_is_rejected():
    _raises("path.waypoints[2]", PathSettings, waypoints=((0, 0, 5), (5, 0, 5), (5, 0, 5)))


@pytest.mark.parametrize("gain", ["k1", "k_xp", "c2", "k11"])
@pytest.mark.parametrize("value", [0.0, -0.1, 1e6])
def test_out_of_range_gains_are_rejected(gain, value):
    err = _raises(f"gains.{gain}", ControllerGains, **{gain: value})
    assert "[1e-6, 1000]" in err.allowed


def test_unknown_toml_keys_are_rejected(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[mpc]\nNc = 3\n")  # mpc lives under guidance
    _raises("mpc", load_scenario, f)
    f.write_text("[guidance.mpc]\nNcc = 3\n")
    err = _raises("guidance.mpc.Ncc", load_scenario, f)
    assert "Nc" in err.allowed


def test_toml_values_are_validated_too(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[guidance.mpc]\nNc = 8\nNp = 6\n")
    _raises("guidance.mpc.Nc", load_scenario, f)
    f.write_text('[waves]\nkind = "tsunami"\n')
    _raises("waves.kind", load_scenario, f)


def test_run_and_wave_ranges():
    _raises("run.substeps", RunSettings, substeps=0)
    _raises("run.u_rd", RunSettings, u_rd=-1.0)
    _raises("waves.height", WaveSettings, height=-1.0)


def test_scenario_round_trips_through_toml(tmp_path):
    sc = Scenario(name="trip").with_changes(
        guidance={"law": "los", "los": {"lookahead": 12.5}, "mpc": {"Nc": 2, "Delta_L": 0.3}},
        waves={"kind": "irregular", "seed": 4}, plant={"hydro_scale": 1.2},
        initial={"surge": 0.8})
    f = tmp_path / "s.toml"
    f.write_text(scenario_to_toml(sc))
    assert load_scenario(f) == sc
    assert load_scenario(f).guidance.los.lookahead == 12.5


def test_mapping_overrides_keep_other_defaults():
    sc = scenario_from_mapping({"gains": {"k1": 0.9}})
    assert sc.gains.k1 == 0.9 and sc.gains.k_xp == ControllerGains().k_xp


def test_time_constants_must_exceed_the_guidance_period():
    with pytest.raises(ParameterError) as info:
        Scenario().with_changes(guidance={"mpc": {"T1": 0.05}})
    assert info.value.field == "guidance.mpc.T1"


def test_unreadable_or_malformed_toml_and_scalar_sections_are_named(tmp_path):
    _raises("--config", load_scenario, tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[waves\nkind = 1\n")
    err = _raises("--config", load_scenario, bad)
    assert "valid TOML" in err.allowed
    bad.write_text("waves = 3\n")
    err = _raises("waves", load_scenario, bad)
    assert "WaveSettings" in err.allowed
