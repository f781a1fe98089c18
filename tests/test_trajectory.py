"""One signals table; Trajectory exports to pandas and xarray keep values, time and units."""

import builtins

import numpy as np
import pytest

from auvlab.fmu.closed_loop import closed_loop_spec
from auvlab.results.trajectory import SIGNAL_INFO, SIGNALS, Trajectory


def _trajectory(n=7):
    rng = np.random.default_rng(3)
    signals = {name: rng.normal(size=n) for name in SIGNALS}
    signals["t"] = np.arange(n) * 0.1
    return Trajectory(signals, {"scenario": "demo", "qp_failures": 2, "path_end": True,
                                "stop_reason": "duration", "waypoints": [(0, 1, 2)]})


def test_the_signals_table_is_the_column_order_and_knows_every_unit():
    assert SIGNALS[0] == "t" and len(SIGNALS) == len(set(SIGNALS)) == len(SIGNAL_INFO)
    expected = {"t": "s", "xi": "m", "zeta": "m", "theta": "rad", "u_r": "m/s", "q": "rad/s",
                "X_tau": "N", "n_p": "rpm", "delta_s": "rad", "d_hat_u": "m/s2"}
    assert {k: SIGNAL_INFO[k].unit for k in expected} == expected
    assert SIGNAL_INFO["y_e"].label() == "$y_e$ (m)"
    assert SIGNAL_INFO["sigma"].label() == r"$\sigma$"


def test_fmu_outputs_take_their_units_from_the_table():
    outputs = {v.name: v for v in closed_loop_spec().variables if v.causality == "output"}
    for name in SIGNALS[1:]:
        assert outputs[name].unit == (SIGNAL_INFO[name].unit or None), name
        assert outputs[name].description == SIGNAL_INFO[name].description


def test_to_pandas_keeps_values_time_index_and_units():
    traj = _trajectory()
    df = traj.to_pandas()
    assert df.index.name == "t" and np.array_equal(df.index.to_numpy(), traj.t)
    assert list(df.columns) == list(SIGNALS[1:])
    for name in ("xi", "delta_r", "qp_status"):
        assert np.array_equal(df[name].to_numpy(), traj[name])
    assert df.attrs["units"]["psi"] == "rad" and df.attrs["meta"]["qp_failures"] == 2


def test_to_xarray_has_cf_units_on_every_variable():
    traj = _trajectory()
    ds = traj.to_xarray()
    assert ds["t"].attrs["units"] == "s" and np.array_equal(ds["t"].values, traj.t)
    assert ds["u_F"].attrs["units"] == "m/s"
    assert ds["u_F"].attrs["long_name"] == SIGNAL_INFO["u_F"].description
    assert np.array_equal(ds["eta"].values, traj["eta"])
    assert ds.attrs["scenario"] == "demo" and ds.attrs["path_end"] == "True"
    assert ds.attrs["waypoints"] == "[(0, 1, 2)]"


def test_a_missing_optional_dependency_names_the_extra(monkeypatch):
    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas":
            raise ImportError("no pandas here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    with pytest.raises(ImportError, match=r"auvlab\[data\]"):
        _trajectory().to_pandas()


def test_unknown_signals_get_a_question_mark_unit():
    traj = Trajectory({"t": np.zeros(2), "custom": np.ones(2)})
    assert traj.units == {"t": "s", "custom": "?"}


# ---------------------------------------------------------------- files (docs/results.md)
def test_csv_carries_a_units_line_that_pandas_skips_and_from_csv_reads(tmp_path):
    import pandas as pd

    traj = _trajectory()
    traj.signals["xi"][2] = np.inf
    traj.signals["eta"][3] = np.nan
    path = traj.to_csv(tmp_path / "t.csv")
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0].split(",") == list(SIGNALS)
    assert lines[1].startswith("# units: s,m,m,m,rad,rad,m/s,")
    units = lines[1][len("# units: "):].split(",")
    assert dict(zip(SIGNALS, units, strict=True)) == {n: SIGNAL_INFO[n].unit for n in SIGNALS}
    df = pd.read_csv(path, comment="#")
    assert list(df.columns) == list(SIGNALS) and len(df) == len(traj)
    assert np.array_equal(df["t"].to_numpy(), traj.t)
    assert df["xi"][2] == np.inf and np.isnan(df["eta"][3])
    back = Trajectory.from_csv(path)
    assert back.names == SIGNALS and back.units == traj.units
    for name in SIGNALS:
        assert np.array_equal(back[name], traj[name], equal_nan=True), name


def test_csv_units_of_unknown_columns_come_back_and_wrong_units_are_named(tmp_path):
    from auvlab.errors import ParameterError

    f = tmp_path / "c.csv"
    f.write_text("t,y_e,thrust_kN\n# units: s,m,kN\n0.0,1.0,2.0\n0.1,0.5,2.5\n")
    back = Trajectory.from_csv(f)
    assert back.units == {"t": "s", "y_e": "m", "thrust_kN": "kN"}
    assert np.array_equal(back["thrust_kN"], [2.0, 2.5])
    f.write_text("t,y_e\n0.0,1.0\n")  # written before the units line existed
    assert Trajectory.from_csv(f).units == {"t": "s", "y_e": "m"}
    f.write_text("t,psi\n# units: s,deg\n0.0,90.0\n")
    with pytest.raises(ParameterError) as info:
        Trajectory.from_csv(f)
    assert "unit of psi" in info.value.field and info.value.value == "deg"
    f.write_text("t,psi\n# units: s\n0.0,1.0\n")
    with pytest.raises(ParameterError, match="1 units"):
        Trajectory.from_csv(f)


def test_json_keeps_inf_nan_and_none_apart_and_reads_them_back(tmp_path):
    import json
    import math

    from auvlab.results.io import read_json, write_json

    data = {"inf": math.inf, "minus_inf": -math.inf, "nan": math.nan, "none": None,
            "x": 0.1, "tiny": 5e-324, "big": -1.7976931348623157e308, "n": 3,
            "array": np.array([1.5, np.inf, -np.inf, np.nan]), "np_scalar": np.float64(-np.inf),
            "nested": [{"t_conv": math.inf}, (2.0, math.nan)], "text": "inf"}
    path = write_json(tmp_path / "r.json", data)

    def reject(token):
        raise AssertionError(f"non-standard JSON token {token}")

    raw = json.loads(path.read_text(encoding="utf-8"), parse_constant=reject)  # strict JSON
    assert raw["inf"] == "Infinity" and raw["minus_inf"] == "-Infinity"
    assert raw["nan"] == "NaN" and raw["none"] is None
    back = read_json(path)
    assert back["inf"] == math.inf and back["minus_inf"] == -math.inf
    assert math.isnan(back["nan"]) and back["none"] is None
    assert back["x"] == 0.1 and back["tiny"] == 5e-324 and back["big"] == data["big"]
    assert back["n"] == 3 and isinstance(back["n"], int)
    assert back["array"][:3] == [1.5, math.inf, -math.inf] and math.isnan(back["array"][3])
    assert back["np_scalar"] == -math.inf
    assert back["nested"][0]["t_conv"] == math.inf and math.isnan(back["nested"][1][1])
    assert back["text"] == "inf"  # only the three spellings are numbers
