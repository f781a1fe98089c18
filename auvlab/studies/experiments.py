"""The paper's path-following experiments (Sec. 5.2-5.3) as scenarios.

Six cases, all from the initial pose [0 0 3 0 -pi/2] at u_rd = 1 m/s on the same path:

==============  ============================================================================
case            what
==============  ============================================================================
still_mpc       still water, MPC guidance, Delta_L = 0 (Sec. 5.2)
still_los1      still water, LOS with lookahead 5 m (LOS-1)
still_los2      still water, LOS with lookahead 15 m (LOS-2)
wave_los1       1 m regular wave, LOS-1 (Sec. 5.3)
wave_los2       1 m regular wave, LOS-2 (the paper does not say which lookahead it used)
wave_mpc        1 m regular wave, MPC with boundary layer Delta_L = 0.5 m
==============  ============================================================================

The wave is this package's default regular wave (height 1 m, period 6 s, travelling at
45 deg, beam-on to the mean course of the default path); the paper gives only the height.
A base scenario with waves (e.g. irregular, from ``auvlab reproduce --config``) keeps its
sea for the wave cases; the still-water cases always have none.
Nothing here is tuned to reproduce the paper's numbers.
"""

from __future__ import annotations

from collections.abc import Sequence

from auvlab.errors import ParameterError
from auvlab.settings.scenario import Scenario

PAPER_CASES: tuple[str, ...] = (
    "still_mpc", "still_los1", "still_los2", "wave_los1", "wave_los2", "wave_mpc",
)
"""The paper's six path-following cases of Sec. 5.2 (still water) and 5.3 (1 m wave)."""
LOS1_LOOKAHEAD = 5.0  # m, the paper's LOS-1
LOS2_LOOKAHEAD = 15.0  # m, the paper's LOS-2
WAVE_BOUNDARY_LAYER = 0.5  # m, Delta_L of Sec. 5.3


def paper_scenario(case: str, waypoints: Sequence[Sequence[float]] | None = None,
                   base: Scenario | None = None) -> Scenario:
    """The scenario of one paper case, optionally on other waypoints or another base."""
    if case not in PAPER_CASES:
        raise ParameterError("case", case, "one of " + ", ".join(PAPER_CASES))
    sc = base or Scenario()
    water, law = case.split("_")
    changes: dict[str, dict[str, object]] = {"guidance": {}, "waves": {}}
    if waypoints is not None:
        changes["path"] = {"waypoints": tuple(tuple(float(c) for c in p) for p in waypoints)}
    if water == "still":
        changes["waves"]["kind"] = "none"
    elif sc.waves.kind == "none":
        changes["waves"]["kind"] = "regular"  # the base's height, period, direction
    if law == "mpc":
        changes["guidance"]["law"] = "mpc"
        changes["guidance"]["mpc"] = {
            "Delta_L": WAVE_BOUNDARY_LAYER if water == "wave" else 0.0}
    else:
        changes["guidance"]["law"] = "los"
        changes["guidance"]["los"] = {
            "lookahead": LOS1_LOOKAHEAD if law == "los1" else LOS2_LOOKAHEAD}
    sc = sc.with_changes(**changes)
    return sc.with_changes(name=case)


def paper_scenarios(waypoints: Sequence[Sequence[float]] | None = None,
                    base: Scenario | None = None) -> dict[str, Scenario]:
    """All six cases, keyed by case name, in the order of
    [`PAPER_CASES`][auvlab.studies.experiments.PAPER_CASES]."""
    return {case: paper_scenario(case, waypoints, base) for case in PAPER_CASES}
