"""Valid settings never crash the closed loop (issue 13 item 2): runs that leave the physical
envelope of auvlab.model.envelope end with stop_reason "diverged" and a one-line
meta["divergence"] naming the time, the signal and the likely setting, the same on the
Python reference and the C engine; a start outside the envelope is a ParameterError naming
the setting; settings the schema refuses are refused by name.

"Really left the envelope" is checked apart from the code that decides it: the two engines
(independent implementations) must report the same signal with values that agree, beyond
the bound written here as a number, and the run's last sample must still be inside (the
run ends with the sample before the exit)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from auvlab import engine
from auvlab.errors import ParameterError
from auvlab.model import envelope
from auvlab.model import loop as loop_module
from auvlab.model.control.adsmc import ieee_divide
from auvlab.model.loop import simulate
from auvlab.settings.scenario import Scenario

needs_c = pytest.mark.skipif(not engine.engine_status()[0],
                             reason="the C engine cannot be built here")

GAINS = ("k_xp", "k1", "k2", "k3", "k4", "k5", "k6", "k7", "k8", "k9", "k10", "k11",
         "c1", "c2", "c3")
#: The bounds as the issue and the docstring state them, written out independently.
BOUND = {"u_r": 10.0, "v_r": 10.0, "w_r": 10.0, "q": 10.0, "r": 10.0, "theta": math.pi / 2,
         "x_e": 1000.0, "y_e": 1000.0, "z_e": 1000.0}
TEXT = re.compile(r"^(?P<sig>\w+) = (?P<val>\S+) (?P<unit>\S*) ?at t = (?P<t>\S+) s: .+ left "
                  r"the envelope \(.+\); likely setting: (?P<setting>[\w.]+) \(.+\)$")

# the issue's crashing inputs that the settings accept (at their accepted extremes)
DIVERGING = {
    "coarse_step": ({"run": {"guidance_period": 10.0},
                     "guidance": {"mpc": {"T1": 10.5, "T2": 10.5}}}, "run.guidance_period"),
    "all_gains_1000": ({"gains": dict.fromkeys(GAINS, 1000.0)}, "gains.k4"),
    "tiny_fin_moment": ({"vehicle": {"M_uuds": 1e-6}}, "vehicle.M_uuds"),
}


def _parse(text: str) -> dict[str, str]:
    m = TEXT.match(text)
    assert m, text
    return m.groupdict()


def _check_diverged(traj, setting: str) -> tuple[str, float, float]:  # noqa: ANN001
    meta = traj.meta
    assert meta["stop_reason"] == "diverged"
    text = meta["divergence"]
    assert isinstance(text, str) and "\n" not in text
    got = _parse(text)
    assert got["setting"] == setting
    sig, value, t = got["sig"], float(got["val"]), float(got["t"])
    assert abs(value) > BOUND[sig], text  # beyond the stated bound
    assert len(traj) >= 1 and t > traj.t[-1]  # the exit came after the last sample
    last = {name: float(traj[name][-1]) for name in BOUND}
    for name, bound in BOUND.items():  # ... which is still inside
        assert abs(last[name]) < bound, (name, last[name])
    return sig, value, t


@pytest.mark.parametrize("case", DIVERGING)
def test_issue_inputs_diverge_by_name_on_the_python_engine(case: str) -> None:
    changes, setting = DIVERGING[case]
    traj = simulate(Scenario().with_changes(**changes))
    _check_diverged(traj, setting)


@needs_c
@pytest.mark.parametrize("case", DIVERGING)
def test_both_engines_report_the_same_divergence(case: str) -> None:
    changes, setting = DIVERGING[case]
    sc = Scenario().with_changes(**changes)
    py, c = simulate(sc), engine.simulate(sc, engine="c")
    sig_p, val_p, t_p = _check_diverged(py, setting)
    sig_c, val_c, t_c = _check_diverged(c, setting)
    assert (sig_p, t_p) == (sig_c, t_c)
    assert val_p == pytest.approx(val_c, rel=1e-3)
    assert len(py) == len(c)
    assert py.meta == c.meta  # the same text, on the same samples


def test_a_coarse_step_is_caught_while_the_state_is_still_finite() -> None:
    changes, _ = DIVERGING["coarse_step"]
    traj = simulate(Scenario().with_changes(**changes))
    got = _parse(traj.meta["divergence"])
    assert got["sig"] == "u_r" and math.isfinite(float(got["val"]))
    assert all(np.isfinite(traj[name]).all() for name in traj.names)


@pytest.mark.parametrize("field, value", [
    ("initial.surge", -100.0), ("vehicle.M_uuds", 1e-300), ("waves.water_depth", 1e-300),
])
def test_the_issue_inputs_the_schema_refuses_are_refused_by_name(field: str,
                                                                  value: float) -> None:
    section, _, name = field.partition(".")
    changes: dict[str, dict[str, object]] = {section: {name: value}}
    if section == "waves":
        changes["waves"]["kind"] = "regular"
    with pytest.raises(ParameterError) as info:
        Scenario().with_changes(**changes)
    assert info.value.field == field


@pytest.mark.parametrize("engine_name", ["python", pytest.param("c", marks=needs_c)])
def test_a_start_outside_the_envelope_is_a_named_error(engine_name: str) -> None:
    # 5 km east of a path that is about 100 m long: the nearest path point is its end,
    # so without the check the target would start at the path end (no sample at all)
    sc = Scenario().with_changes(initial={"xi": 5000.0})
    with pytest.raises(ParameterError) as info:
        engine.simulate(sc, engine=engine_name)
    assert info.value.field == "initial.xi" and info.value.value == 5000.0
    assert "t = 0 s" in str(info.value) and "1000 m" in str(info.value)


@pytest.mark.parametrize("changes", [
    {"initial": {"surge": -10.0}},  # the largest reverse start the settings accept
    {"initial": {"surge": 0.0}},  # fins at their floor speed
    {"waves": {"kind": "regular", "water_depth": 0.01}},  # the shallowest sea accepted
    {},  # nominal
], ids=["surge_minus_10", "surge_0", "depth_1cm", "nominal"])
@pytest.mark.parametrize("engine_name", ["python", pytest.param("c", marks=needs_c)])
def test_extreme_valid_starts_run_without_diverging(changes: dict, engine_name: str) -> None:
    sc = Scenario().with_changes(**changes).with_changes(run={"duration": 15.0})
    traj = engine.simulate(sc, engine=engine_name)
    assert traj.meta["stop_reason"] == "duration" and "divergence" not in traj.meta
    assert len(traj) == 151
    assert all(np.isfinite(traj[name]).all() for name in traj.names)


def test_an_arithmetic_error_in_a_step_is_a_non_finite_state(monkeypatch) -> None:  # noqa: ANN001
    real = loop_module.pitch_law  # the patch point lesson 10 uses
    calls = {"n": 0}

    def failing(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        calls["n"] += 1
        if calls["n"] > 101:
            raise OverflowError("math range error")
        return real(*args, **kwargs)

    monkeypatch.setattr(loop_module, "pitch_law", failing)
    traj = simulate(Scenario().with_changes(run={"duration": 5.0}))
    assert traj.meta["stop_reason"] == "diverged"
    text = traj.meta["divergence"]
    # calls: 1 for the row at t = 0, 4 per RK4 step (10 per period), 1 per row: rows at
    # 0.1 and 0.2 s are calls 42 and 83, so call 102 is in the 5th RK4 step after 0.2 s,
    # which would end at t = 0.25 s
    assert text.startswith("the state is not finite at t = 0.25 s"), text
    assert np.allclose(traj.t, [0.0, 0.1, 0.2])


def test_ieee_divide_gives_what_c_gives() -> None:
    assert ieee_divide(1.0, 4.0) == 0.25
    assert ieee_divide(3.0, 0.0) == math.inf
    assert ieee_divide(-3.0, 0.0) == -math.inf
    assert ieee_divide(3.0, -0.0) == -math.inf
    assert math.isnan(ieee_divide(0.0, 0.0)) and math.isnan(ieee_divide(math.nan, 0.0))


def test_the_envelope_checks_and_their_order() -> None:
    x = [0.0] * 18
    x[5] = 1.0
    assert envelope.state_violation(x) is None
    x[8] = -10.5  # pitch rate beyond 10 rad/s
    assert envelope.state_violation(x) == (5, -10.5)
    x[5] = 11.0  # surge is checked first
    assert envelope.state_violation(x) == (2, 11.0)
    x[0] = math.inf  # a non-finite state before anything else
    assert envelope.state_violation(x) == (1, math.inf)
    x = [0.0] * 18
    x[3] = math.pi / 2  # |theta| < pi/2 strictly
    assert envelope.state_violation(x) == (7, math.pi / 2)
    x[3] = math.pi / 2 - 1e-6  # the largest initial pitch accepted is inside
    assert envelope.state_violation(x) is None
    assert envelope.error_violation(0.0, -1000.0, 0.0) is None
    assert envelope.error_violation(0.0, -1000.5, 2000.0) == (9, -1000.5)
    nan_error = envelope.error_violation(math.nan, 0.0, 0.0)
    assert nan_error is not None and nan_error[0] == 8


def test_likely_setting_rules() -> None:
    base = Scenario()
    assert envelope.likely_setting(base.with_changes(run={"substeps": 1}), "u_r",
                                   1.0)[0] == "run.guidance_period"  # dt = 0.1 s
    assert envelope.likely_setting(base.with_changes(gains={"k8": 50.0}), "q",
                                   1.0)[0] == "gains.k8"
    # a surge gain does not explain a yaw-rate exit
    assert envelope.likely_setting(base.with_changes(gains={"k5": 50.0}), "r",
                                   1.0)[0] != "gains.k5"
    assert envelope.likely_setting(base.with_changes(initial={"yaw_rate": 5.0}), "r",
                                   1.0)[0] == "initial.yaw_rate"
    assert envelope.likely_setting(base, "y_e", 0.0)[0] == "initial.xi"
    setting, why = envelope.likely_setting(base, "u_r", 3.0)
    assert setting == "gains.c1" and "gains.k4" in why and "vehicle" in why


def test_c_core_holds_the_same_envelope() -> None:
    """fmu/envelope.h holds the C envelope; the closed loop and its parts use only it."""
    from auvlab.fmu.build import sources_dir

    src = (Path(sources_dir()) / "envelope.h").read_text()
    users = {name: (Path(sources_dir()) / name).read_text()
             for name in ("closed_loop.c", "closed_loop_parts.h")}
    assert '#include "envelope.h"' in users["closed_loop.c"]
    for name, text in users.items():  # no second definition of a bound or a code
        assert not re.search(r"#define (SPEED|RATE|PITCH|DIVERGENCE)_LIMIT|ENV_INSIDE = ",
                             text), name
    assert "envelope_state(" in users["closed_loop_parts.h"]
    assert "envelope_errors(" in users["closed_loop_parts.h"]

    def define(name: str) -> str:
        m = re.search(rf"#define {name} (.+?)(?:\s*/\*|$)", src, re.M)
        assert m, name
        return m.group(1).strip()

    assert float(define("SPEED_LIMIT")) == envelope.SPEED_LIMIT
    assert float(define("RATE_LIMIT")) == envelope.RATE_LIMIT
    assert define("PITCH_LIMIT") == "(PI / 2)"
    assert float(define("DIVERGENCE_LIMIT")) == envelope.PATH_DISTANCE_LIMIT
    body = re.search(r"enum \{\s*(ENV_INSIDE.+?)\};", src, re.S)
    assert body
    codes = dict(re.findall(r"ENV_(\w+) = (\d+)", body.group(1)))
    names = {"NON_FINITE": "state", "U": "u_r", "V": "v_r", "W": "w_r", "Q": "q", "R": "r",
             "THETA": "theta", "X_E": "x_e", "Y_E": "y_e", "Z_E": "z_e"}
    assert {names[k]: int(v) for k, v in codes.items() if k != "INSIDE"} == {
        v[0]: k for k, v in envelope.CODES.items()}
