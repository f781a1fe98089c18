"""The paper's claims (Sec. 5.2, 5.3 and 6) as data, and the judge that checks them.

Each [`Claim`][auvlab.studies.claims.Claim] of [`CLAIMS`][auvlab.studies.claims.CLAIMS]
names the measurements it is judged on, how they are compared and with which threshold,
and the paper's own number where it gives one. The measurements are a flat mapping
``name -> float`` built from the metrics of the six cases by
[`measurements()`][auvlab.studies.claims.measurements]; names are
``<case>.<metric>`` (a metric of ``auvlab.results.metrics``, or one of the per-case
aggregates below), ``mpc.*`` and ``still.*`` (worst over a group of cases),
``reduction.<los case>.<metric>`` (percent, positive = MPC lower, Sec. 5.3),
``timing.*`` (ms) and ``window.start`` / ``window.end`` (s).

Two rules turn the comparisons into a verdict:

* ``"all"``: every [`Condition`][auvlab.studies.claims.Condition] holds -> ``"yes"``,
  else ``"no"``;
* ``"paper number"`` (the rudder reductions): a measurement within ``tolerance`` of the
  paper's number (inclusive) counts as reproduced; both -> ``"yes"``, one ->
  ``"yes (vs LOS-1 only)"`` (the paper does not say which lookahead it compared
  against), none but all of the paper's sign -> ``"direction only"``, else ``"no"``.

A NaN measurement fails every comparison, so an undefined number is never reproduced.
The table is Python data (frozen dataclasses) rather than a TOML file: thresholds are
expressions of the paper's constants (pi/4 of the bound (36), Delta_L), mypy checks the
fields, and it needs no package-data plumbing; ``tests/test_claims.py`` checks that every
name it uses is a measurement.
"""

from __future__ import annotations

import math
import operator
import string
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from auvlab.errors import ParameterError
from auvlab.results.metrics import metric_unit
from auvlab.studies.experiments import WAVE_BOUNDARY_LAYER

CONVERGENCE_BAND = 0.1
"""Band (m, and rad) in which a still-water error counts as converged."""
WAVE_CONVERGENCE_BAND = WAVE_BOUNDARY_LAYER
"""Band (m, rad) for the wave cases: in waves the errors never settle within 0.1 m."""
OVERSHOOT_TOLERANCE = 0.05
"""m: "no overshoot" is judged as an overshoot below half the still-water band."""
QUANTITATIVE_TOLERANCE = 15.0
"""Percentage points within which a rudder reduction counts as the paper's number."""
PAPER_MS_REDUCTION = {"delta_s": 49.0, "delta_r": 46.0}
"""%, Sec. 5.3: MPC's reduction of the mean square of the rudder angles against LOS."""
PAPER_IS_REDUCTION = {"delta_s": 73.0, "delta_r": 71.0}
"""%, Sec. 5.3: the same for the integral of square."""
PAPER_MPC_STEP_MS = 10.0
"""ms, Sec. 6: the paper's MPC step (Matlab quadprog on an i5-3230M) is under this."""
COMMAND_BOUND_SLACK = 1e-9
"""rad: rounding allowed on the bounds (36) and the stability condition (40)."""

STILL_CASES: tuple[str, ...] = ("still_mpc", "still_los1", "still_los2")
MPC_CASES: tuple[str, ...] = ("still_mpc", "wave_mpc")
OPERATORS: dict[str, Any] = {"<": operator.lt, "<=": operator.le, ">": operator.gt,
                             ">=": operator.ge}
RULES = ("all", "paper number")


@dataclass(frozen=True)
class Condition:
    """``measurement op threshold``; the threshold is a number or another measurement."""

    measurement: str
    op: str
    threshold: float | str

    def __post_init__(self) -> None:
        if self.op not in OPERATORS:
            raise ParameterError("Condition.op", self.op, "one of " + ", ".join(OPERATORS))

    def names(self) -> tuple[str, ...]:
        """The measurements this condition reads."""
        return (self.measurement,) + ((self.threshold,) if isinstance(self.threshold, str)
                                      else ())

    def holds(self, values: Mapping[str, float]) -> bool:
        rhs = (_lookup(values, self.threshold) if isinstance(self.threshold, str)
               else self.threshold)
        return bool(OPERATORS[self.op](_lookup(values, self.measurement), rhs))

    def text(self) -> str:
        """E.g. ``still_mpc.overshoot_position < 0.05``."""
        rhs = self.threshold if isinstance(self.threshold, str) else f"{self.threshold:.10g}"
        return f"{self.measurement} {self.op} {rhs}"


@dataclass(frozen=True)
class Claim:
    """One statement of the paper and how auvlab judges it.

    ``statement`` and ``measured`` are templates filled from the measurements
    (``{name:format}``; the conversions ``!l`` and ``!t`` of
    [`fill()`][auvlab.studies.claims.fill] write a reduction as "49.0 % lower" / "12.0 %
    higher" and a step time as "0.52 ms" / "not timed").
    """

    id: str
    section: str
    statement: str
    paper: str
    measured: str
    rule: str = "all"
    conditions: tuple[Condition, ...] = ()
    # "paper number" rule: the paper's value, the (label, measurement) pairs compared with
    # it, and the tolerance (same unit as the value)
    paper_value: float | None = None
    against: tuple[tuple[str, str], ...] = ()
    tolerance: float | None = None

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ParameterError(f"claim {self.id}: rule", self.rule, " or ".join(RULES))
        if self.rule == "all" and not self.conditions:
            raise ParameterError(f"claim {self.id}: conditions", 0, "at least one")
        if self.rule == "paper number" and (self.paper_value is None or not self.against
                                            or self.tolerance is None):
            raise ParameterError(f"claim {self.id}", "incomplete",
                                 "paper_value, against and tolerance")

    def names(self) -> tuple[str, ...]:
        """Every measurement the verdict depends on."""
        if self.rule == "all":
            return tuple(dict.fromkeys(n for c in self.conditions for n in c.names()))
        return tuple(name for _, name in self.against)

    def judged_on(self) -> list[str]:
        """The comparisons, as text, for the record."""
        if self.rule == "all":
            return [c.text() for c in self.conditions]
        return [f"|{name} - {self.paper_value:g}| <= {self.tolerance:g}"
                for _, name in self.against]


@dataclass(frozen=True)
class Verdict:
    """A claim judged: the filled texts, the verdict and the numbers it was judged on."""

    id: str
    section: str
    statement: str
    paper: str
    measured: str
    verdict: str
    judged_on: list[str] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)

    @property
    def reproduced(self) -> bool:
        """``"yes"`` or ``"yes (vs ... only)"``."""
        return self.verdict.startswith("yes")


def _lookup(values: Mapping[str, float], name: str) -> float:
    try:
        return float(values[name])
    except KeyError:
        raise ParameterError("measurement", name, "a name of measurements() (missing from "
                             "the mapping given to the judge)") from None


class _Filler(string.Formatter):
    """str.format with whole dotted names as keys and two conversions: ``!l`` (a
    reduction in percent as lower / higher) and ``!t`` (a step time in ms to 3
    significant digits, 0.00024 ms as well as 3.2 ms, or "not timed" when NaN)."""

    def get_field(self, field_name: str, args: Sequence[Any],
                  kwargs: Mapping[str, Any]) -> tuple[Any, str]:
        return _lookup(kwargs, field_name), field_name

    def convert_field(self, value: Any, conversion: str | None) -> Any:
        if conversion == "l":
            return lower_text(value)
        if conversion == "t":
            return f"{value:.3g} ms" if math.isfinite(value) else "not timed"
        return super().convert_field(value, conversion)


def fill(template: str, values: Mapping[str, float]) -> str:
    """``template`` with ``{name}`` fields taken from ``values`` (dotted names whole)."""
    return _Filler().vformat(template, (), values)


def percent_text(x: float) -> str:
    """A reduction in percent; ratios of two near-zero statistics are shown as a bound."""
    if not math.isfinite(x):
        return "n/a"
    if abs(x) > 999.0:
        return "< -999" if x < 0 else "> 999"
    return f"{x:.1f}"


def lower_text(reduction: float) -> str:
    """'49.0 % lower' for a positive reduction, '12.0 % higher' for a negative one."""
    if not math.isfinite(reduction):
        return "n/a"
    word = "lower" if reduction >= 0 else "higher"
    return f"{percent_text(abs(reduction))} % {word}"


def _paper_number_verdict(claim: Claim, values: Mapping[str, float]) -> str:
    assert claim.paper_value is not None and claim.tolerance is not None
    got = [(label, _lookup(values, name)) for label, name in claim.against]
    near = [label for label, v in got if abs(v - claim.paper_value) <= claim.tolerance]
    if len(near) == len(got):
        return "yes"
    if near:
        return f"yes (vs {' and '.join(near)} only)"
    sign = math.copysign(1.0, claim.paper_value)
    return "direction only" if all(sign * v > 0 for _, v in got) else "no"


def judge_claim(claim: Claim, values: Mapping[str, float]) -> Verdict:
    """One claim against the measurements."""
    if claim.rule == "all":
        verdict = "yes" if all(c.holds(values) for c in claim.conditions) else "no"
    else:
        verdict = _paper_number_verdict(claim, values)
    return Verdict(claim.id, claim.section, fill(claim.statement, values), claim.paper,
                   fill(claim.measured, values), verdict, claim.judged_on(),
                   {n: _lookup(values, n) for n in claim.names()})


def judge(values: Mapping[str, float], claims: Iterable[Claim] | None = None,
          ) -> list[Verdict]:
    """Every claim of ``claims`` (default [`CLAIMS`][auvlab.studies.claims.CLAIMS])
    against the measurements, in the table's order.

    Raises:
        ParameterError: naming a measurement a claim needs that ``values`` lacks.
    """
    return [judge_claim(c, values) for c in (CLAIMS if claims is None else claims)]


# ----------------------------------------------------------------------------- measurements
def _worst(xs: Iterable[float]) -> float:
    """Largest value; NaN if any is NaN (Python's max would depend on the order)."""
    vals = list(xs)
    return math.nan if any(math.isnan(v) for v in vals) else max(vals)


def measurements(metrics: Mapping[str, Mapping[str, float]],
                 statistics: Mapping[str, Mapping[str, float]],
                 reductions: Mapping[str, Mapping[str, float]],
                 timing: Mapping[str, Mapping[str, Any]], window: tuple[float, float],
                 u_rd: float = 1.0) -> dict[str, float]:
    """The flat mapping the claims are judged on.

    Args:
        metrics: ``case -> case_metrics(...)`` (plus the ``_whole_run`` rudder entries).
        statistics: ``case -> signal_statistics(...)``.
        reductions: ``los case -> metric -> reduction_percent(mpc, los)``.
        timing: the MPC step time, ``{"daqp": {"median_ms": ...}, "cvxpy": {...},
            "runs": {...}}`` (``runs``: as the runs measured it, on either engine).
        window: the statistics window (s).
        u_rd: the desired surge speed the speeds should converge to (m/s).

    Besides every ``<case>.<metric>``, each case gets ``convergence_time_position``,
    ``overshoot_position`` and ``max_abs_window_position`` (the worse of y_e and z_e) and
    ``speed_error_u_r`` / ``speed_error_u_F`` (|median over the window - u_rd|).
    """
    out: dict[str, float] = {"window.start": float(window[0]), "window.end": float(window[1])}
    for case, m in metrics.items():
        row = {**m, **statistics.get(case, {})}
        for key, value in row.items():
            out[f"{case}.{key}"] = float(value)
        for agg in ("convergence_time", "overshoot", "max_abs_window"):
            out[f"{case}.{agg}_position"] = _worst(
                [float(m[f"{agg}_y_e"]), float(m[f"{agg}_z_e"])])
        if case in statistics:
            for sig in ("u_r", "u_F"):
                out[f"{case}.speed_error_{sig}"] = abs(
                    float(statistics[case][f"median_window_{sig}"]) - u_rd)
    groups = {"still": [c for c in STILL_CASES if c in statistics],
              "mpc": [c for c in MPC_CASES if c in statistics]}
    out["still.max_abs_window_v_r_w_r"] = _worst(
        float(statistics[c][f"max_abs_window_{s}"]) for c in groups["still"]
        for s in ("v_r", "w_r"))
    for key in ("max_stability_condition", "max_abs_theta_ed", "max_abs_psi_ed"):
        out[f"mpc.{key}"] = _worst(float(statistics[c][key]) for c in groups["mpc"])
    for los, red in reductions.items():
        for key, value in red.items():
            out[f"reduction.{los}.{key}"] = float(value)
    medians = {b: float(timing[b]["median_ms"]) if b in timing else math.nan
               for b in ("daqp", "cvxpy", "runs")}
    for b, median in medians.items():
        out[f"timing.{b}_median_ms"] = median
    timed = [x for x in medians.values() if math.isfinite(x)]
    out["timing.step_ms"] = max(timed) if timed else math.nan
    return out


#: Units of the measurements that aggregate several metrics of a case.
_AGGREGATE_UNITS = {"convergence_time_position": "s", "overshoot_position": "m",
                    "max_abs_window_position": "m", "max_abs_window_v_r_w_r": "m/s",
                    "speed_error_u_r": "m/s", "speed_error_u_F": "m/s"}


def measurement_unit(name: str) -> str:
    """Unit of a measurement of [`measurements()`][auvlab.studies.claims.measurements]."""
    head, _, rest = name.partition(".")
    if head == "reduction":
        return "%"
    if head == "timing":
        return "ms"
    if head == "window":
        return "s"
    return _AGGREGATE_UNITS.get(rest) or metric_unit(rest)


# ----------------------------------------------------------------------------- the table
def _rudder_claims() -> tuple[Claim, ...]:
    out = []
    for kind, paper, span in (("ms", PAPER_MS_REDUCTION, "window from {window.start:.0f} s"),
                              ("is", PAPER_IS_REDUCTION, "whole run")):
        word = "mean square" if kind == "ms" else "integral of square"
        for rudder, label in (("delta_s", "horizontal"), ("delta_r", "vertical")):
            key = f"{kind}_{rudder}" if kind == "ms" else f"{kind}_{rudder}_whole_run"
            out.append(Claim(
                f"{kind}_{rudder}_reduction", "5.3",
                f"MPC lowers the {word} of the {label} rudder angle vs LOS ({span})",
                f"{paper[rudder]:.0f} % lower",
                f"{{reduction.wave_los1.{key}!l}} than LOS-1, "
                f"{{reduction.wave_los2.{key}!l}} than LOS-2",
                rule="paper number", paper_value=paper[rudder],
                against=(("LOS-1", f"reduction.wave_los1.{key}"),
                         ("LOS-2", f"reduction.wave_los2.{key}")),
                tolerance=QUANTITATIVE_TOLERANCE))
    return tuple(out)


def _each_still(metric: str, op: str, threshold: float) -> tuple[Condition, ...]:
    return tuple(Condition(f"{c}.{metric}", op, threshold) for c in STILL_CASES)


_AFTER = "after {window.start:.0f} s"

CLAIMS: tuple[Claim, ...] = (
    Claim("still_errors_converge", "5.2",
          "Still water: position and attitude errors are stabilised to zero with both "
          "guidance laws", "errors converge to 0",
          "; ".join(f"{c}: max |y_e|, |z_e| {_AFTER} = {{{c}.max_abs_window_position:.3f}} m"
                    for c in STILL_CASES),
          conditions=tuple(cond for c in STILL_CASES for cond in (
              Condition(f"{c}.convergence_time_position", "<", math.inf),
              Condition(f"{c}.max_abs_window_position", "<", CONVERGENCE_BAND))),
          ),
    Claim("los1_overshoots", "5.2", "A small lookahead (LOS-1) is prone to overshoot",
          "LOS-1 overshoots more than LOS-2",
          "overshoot before {window.start:.0f} s: LOS-1 {still_los1.overshoot_position:.3f} m, "
          "LOS-2 {still_los2.overshoot_position:.3f} m",
          conditions=(Condition("still_los1.overshoot_position", ">",
                                "still_los2.overshoot_position"),)),
    Claim("los2_converges_slowly", "5.2", "A large lookahead (LOS-2) converges slowly",
          "LOS-2 converges later than LOS-1",
          "time to stay within {still_los1.convergence_band:g} m: "
          "LOS-1 {still_los1.convergence_time_position:.1f} s, "
          "LOS-2 {still_los2.convergence_time_position:.1f} s",
          conditions=(Condition("still_los2.convergence_time_position", ">",
                                "still_los1.convergence_time_position"),)),
    Claim("mpc_converges_first", "5.2", "MPC: position errors converge faster than with LOS",
          "MPC converges first",
          "MPC {still_mpc.convergence_time_position:.1f} s, "
          "LOS-1 {still_los1.convergence_time_position:.1f} s, "
          "LOS-2 {still_los2.convergence_time_position:.1f} s",
          conditions=tuple(Condition("still_mpc.convergence_time_position", "<",
                                     f"{los}.convergence_time_position")
                           for los in ("still_los1", "still_los2"))),
    Claim("mpc_no_overshoot", "5.2", "MPC: no overshoot",
          f"overshoot 0 (judged: < {OVERSHOOT_TOLERANCE} m)",
          "MPC overshoot {still_mpc.overshoot_position:.3f} m (worst of y_e, z_e, before "
          "{window.start:.0f} s)",
          conditions=(Condition("still_mpc.overshoot_position", "<", OVERSHOOT_TOLERANCE),)),
    Claim("mpc_commands_bounded", "5.2",
          "MPC commands satisfy the bounds (36) and the stability condition (40)",
          "k_theta, k_psi <= 0; |theta_ed| <= pi/4, |psi_ed| <= pi/2",
          "max(k_theta, k_psi) = {mpc.max_stability_condition:.1e} rad; "
          "max |theta_ed| = {mpc.max_abs_theta_ed:.3f} rad, "
          "max |psi_ed| = {mpc.max_abs_psi_ed:.3f} rad",
          conditions=(
              Condition("mpc.max_stability_condition", "<=", COMMAND_BOUND_SLACK),
              Condition("mpc.max_abs_theta_ed", "<=", math.pi / 4 + COMMAND_BOUND_SLACK),
              Condition("mpc.max_abs_psi_ed", "<=", math.pi / 2 + COMMAND_BOUND_SLACK))),
    Claim("speeds_converge", "5.2", "u_r and the target speed u_F converge to u_rd = 1 m/s",
          "u_r, u_F -> 1 m/s",
          "; ".join(f"{c}: median u_r {{{c}.median_window_u_r:.3f}}, "
                    f"u_F {{{c}.median_window_u_F:.3f}}" for c in STILL_CASES),
          conditions=_each_still("speed_error_u_r", "<", 0.01)
          + _each_still("speed_error_u_F", "<", 0.02)),
    Claim("sway_heave_small", "5.2",
          "Sway and heave relative velocities converge and stay very small", "v_r, w_r small",
          f"max |v_r|, |w_r| {_AFTER}: {{still.max_abs_window_v_r_w_r:.4f}} m/s",
          conditions=(Condition("still.max_abs_window_v_r_w_r", "<", 0.05),)),
    Claim("waves_within_boundary_layer", "5.3",
          "In waves the lateral and vertical errors (MPC) converge within the boundary "
          f"layer Delta_L = {WAVE_BOUNDARY_LAYER} m", "|y_e|, |z_e| < Delta_L",
          "share of the window inside: {wave_mpc.boundary_layer_share:.1%}",
          conditions=(Condition("wave_mpc.boundary_layer_share", ">", 0.95),)),
    *_rudder_claims(),
    Claim("mpc_step_under_10ms", "6", "The MPC guidance step takes under 10 ms",
          f"< {PAPER_MPC_STEP_MS:.0f} ms (Matlab)",
          "median step in the runs {timing.runs_median_ms!t}; the Python back ends on "
          "the runs' states: daqp {timing.daqp_median_ms!t}, "
          "cvxpy {timing.cvxpy_median_ms!t}",
          conditions=(Condition("timing.step_ms", "<", PAPER_MPC_STEP_MS),)),
)
"""The paper's claims of Sec. 5.2-5.3 and 6, in the order of the report."""

__all__ = ["CLAIMS", "Claim", "Condition", "Verdict", "judge", "judge_claim",
           "measurements"]
