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
