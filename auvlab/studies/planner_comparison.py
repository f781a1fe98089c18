"""PSO against IPSO over many seeds, per initialisation, beside the paper's Sec. 5.1 means.

The paper reports mean fitness (14) 151.2 for PSO and 141.4 for IPSO (three paths each,
Fig. 2); it does not say how its swarm started, so every initialisation is compared.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from auvlab.planning.planner import PlanBatch, PlanResult, plan_many
from auvlab.settings.planner import INITIALISATIONS, METHODS, PlannerSettings

PAPER_MEAN_FITNESS = {"pso": 151.2, "ipso": 141.4}


@dataclass(frozen=True)
class ComparisonRow:
    method: str
    init: str
    batch: PlanBatch


def compare(settings: PlannerSettings, seeds: Sequence[int],
            methods: Sequence[str] = METHODS, inits: Sequence[str] = INITIALISATIONS,
            progress: Callable[[str, str, int, PlanResult], None] | None = None,
            ) -> list[ComparisonRow]:
    """Plan with every (method, init) over ``seeds``; other settings from ``settings``."""
    rows = []
    for init in inits:
        for method in methods:
            s = settings.with_changes(method=method, init=init)

            def tick(i: int, r: PlanResult, m: str = method, n: str = init) -> None:
                if progress is not None:
                    progress(m, n, i, r)

            rows.append(ComparisonRow(method, init, plan_many(s, seeds, progress=tick)))
    return rows


def markdown_table(rows: Sequence[ComparisonRow]) -> str:
    """The comparison as a Markdown table (fitness F of eq. 14; lower is better)."""
    head = ("| method | init | runs | mean F | median F | min F | max F | feasible (d_omega) "
            "| feasible (dense) | min clearance (m) | paper mean F |")
    lines = [head, "|" + "---|" * 11]
    for row in rows:
        s = row.batch.statistics
        lines.append(
            f"| {row.method.upper()} | {row.init} | {s.runs} | {s.mean:.1f} | {s.median:.1f} "
            f"| {s.min:.1f} | {s.max:.1f} | {100 * s.feasible_share:.0f} % "
            f"| {100 * s.dense_feasible_share:.0f} % | {s.min_clearance:.3f} "
            f"| {PAPER_MEAN_FITNESS[row.method]:.1f} |")
    return "\n".join(lines) + "\n"
