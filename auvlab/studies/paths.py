"""The path the paper's experiments follow: today's IPSO plan, the paper's "path 1", or the
documented fixed path.

Sec. 5.1 plans three paths with the traditional PSO (paths 1-3) and three with IPSO
(paths 4-6); Sec. 5.2 follows path 1 "since the first path has the greatest curvature".
[`paper_path()`][auvlab.studies.paths.paper_path] does the same: it plans
[`PAPER_PATH_RUNS`][auvlab.studies.paths.PAPER_PATH_RUNS] PSO runs with the seeds
``seed, seed + 1, ...`` (the scheme of ``auvlab plan --runs`` and of the planner
comparison) and follows the one whose spline has the greatest maximum curvature on the
dense re-check (d_omega / dense_factor). Only runs that pass the dense re-check (no sample
in the seabed or above c_max, with the clearance margin) are candidates; the paper shows
only feasible paths. If none passes, the fixed path is followed and the reason given.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvlab.errors import ParameterError, check_int
from auvlab.model.path import NaturalCubicSpline
from auvlab.settings.planner import PlannerSettings
from auvlab.settings.scenario import DEFAULT_WAYPOINTS

PATH_CLEARANCE = 1.0  # m
"""Smallest clearance (m) over the seabed that a planned path must keep to be followed.
The paper's planner lets the path graze the seabed (N1 counts only samples inside it);
the follower deviates by up to ~0.5 m in waves, so the reference keeps 1 m of water."""
PAPER_PATH_RUNS = 3
"""PSO runs planned for the paper's choice of path (its paths 1-3, Sec. 5.1)."""
PATH_CHOICES = ("ipso", "paper")


@dataclass(frozen=True)
class FollowedPath:
    """The waypoints followed and where they came from.

    ``method`` is ``"ipso"``, ``"pso"`` or ``"fixed"``; ``seed`` is None for the fixed
    path; ``max_curvature`` (1/m) is the greatest curvature of the spline at ``d_omega``;
    ``runs`` lists every planned run considered (seed, max curvature, fitness, feasible).
    """

    waypoints: list[list[float]]
    source: str
    choice: str
    method: str
    seed: int | None
    max_curvature: float
    d_omega: float
    runs: list[dict[str, Any]] = field(default_factory=list)

    def record(self) -> dict[str, Any]:
        """The entry of results.json (``path.followed``)."""
        return {"choice": self.choice, "method": self.method, "seed": self.seed,
                "max_curvature": self.max_curvature, "curvature_d_omega": self.d_omega,
                "runs": self.runs}


def spline_max_curvature(waypoints: Sequence[Sequence[float]], d_omega: float) -> float:
    """Greatest curvature (1/m) of the natural spline through ``waypoints``, sampled every
    ``d_omega`` of the parameter (eq. 14's sampling)."""
    return float(np.max(NaturalCubicSpline(waypoints).sample(d_omega)[2]))


def fixed_path(reason: str = "fixed path (auvlab.settings.scenario.DEFAULT_WAYPOINTS)",
               choice: str = "fixed", settings: PlannerSettings | None = None) -> FollowedPath:
    """The documented fixed 6-waypoint path."""
    d = (settings or PlannerSettings()).dense_d_omega
    wps = [list(map(float, p)) for p in DEFAULT_WAYPOINTS]
    return FollowedPath(wps, reason, choice, "fixed", None, spline_max_curvature(wps, d), d)


def _run_record(r: Any) -> dict[str, Any]:
    return {"seed": r.seed, "max_curvature": r.dense.max_curvature, "fitness": r.fitness,
            "feasible": bool(r.feasible and r.dense.feasible)}


def ipso_path(seed: int, settings: PlannerSettings | None = None) -> FollowedPath:
    """One IPSO plan with the paper's Sec. 5.1 settings and a clearance margin of
    [`PATH_CLEARANCE`][auvlab.studies.paths.PATH_CLEARANCE]; the fixed path if the plan is
    infeasible."""
    from auvlab.planning.planner import plan_path

    s = settings or PlannerSettings(clearance=PATH_CLEARANCE)
    plan = plan_path(s.with_changes(method="ipso"), seed=seed)
    if not (plan.feasible and plan.dense.feasible):
        return fixed_path(
            f"fixed path (IPSO seed {seed} was infeasible: N1={plan.n1}, N2={plan.n2}, "
            f"dense N1={plan.dense.n1})", "ipso", s)
    return FollowedPath(
        plan.waypoints.tolist(),
        f"IPSO plan, seed {seed}, clearance >= {s.clearance:g} m, length "
        f"{plan.length:.1f} m, max curvature {plan.max_curvature:.3f} 1/m",
        "ipso", "ipso", int(seed), plan.dense.max_curvature, s.dense_d_omega,
        [_run_record(plan)])


def paper_path(seed: int, runs: int = PAPER_PATH_RUNS,
               settings: PlannerSettings | None = None) -> FollowedPath:
    """The paper's path 1: of ``runs`` PSO plans (seeds ``seed .. seed + runs - 1``), the
    feasible one with the greatest maximum curvature (dense re-check).

    Args:
        seed: first seed.
        runs: number of PSO runs (the paper: 3).
        settings: planner settings (default: Sec. 5.1 with ``clearance`` =
            [`PATH_CLEARANCE`][auvlab.studies.paths.PATH_CLEARANCE]); ``method`` is set
            to ``"pso"``.
    """
    from auvlab.planning.planner import plan_many

    runs = check_int("runs", runs, 1)
    s = (settings or PlannerSettings(clearance=PATH_CLEARANCE)).with_changes(method="pso")
    seeds = list(range(seed, seed + runs))
    batch = plan_many(s, seeds)
    records = [_run_record(r) for r in batch.results]
    feasible = [r for r in batch.results if r.feasible and r.dense.feasible]
    span = f"seeds {seeds[0]}..{seeds[-1]}" if runs > 1 else f"seed {seeds[0]}"
    if not feasible:
        fixed = fixed_path(f"fixed path (none of the {runs} PSO runs, {span}, was feasible)",
                           "paper", s)
        return dataclasses.replace(fixed, runs=records)
    best = max(feasible, key=lambda r: r.dense.max_curvature)
    return FollowedPath(
        best.waypoints.tolist(),
        f"PSO plan, the paper's path 1: seed {best.seed}, the greatest max curvature "
        f"({best.dense.max_curvature:.4f} 1/m) of {runs} PSO runs ({span}; "
        f"{len(feasible)} feasible), clearance >= {s.clearance:g} m, length "
        f"{best.length:.1f} m",
        "paper", "pso", int(best.seed), best.dense.max_curvature, s.dense_d_omega, records)


def choose_path(choice: str, seed: int, fixed: bool = False) -> FollowedPath:
    """The path of ``auvlab reproduce --path choice`` (``fixed`` = ``--fixed-path``)."""
    if choice not in PATH_CHOICES:
        raise ParameterError("path", choice, " or ".join(repr(c) for c in PATH_CHOICES))
    seed = check_int("seed", seed, 0)
    if fixed:
        if choice == "paper":
            raise ParameterError("path", "paper with fixed_path", "one of the two (the fixed "
                                 "path is not planned)")
        return fixed_path()
    return paper_path(seed) if choice == "paper" else ipso_path(seed)
