"""Write docs/parameters.md from the settings schema (run from the repo top).

    python docs/scripts/gen_parameters.py

Every row comes from a field's schema entry (auvlab.settings.schema.setting: unit, range,
description, source) walked with iter_settings(); the budgets from auvlab.settings.budgets.
"""

from __future__ import annotations

import inspect
import math
import sys
from pathlib import Path

from auvlab.settings import budgets
from auvlab.settings.planner import PlannerSettings
from auvlab.settings.scenario import Scenario
from auvlab.settings.schema import Spec, iter_settings
from auvlab.studies.sweep.spec import MetricSettings, SweepHeader

TREES = [
    ("Scenario (`auvlab follow --config`, `[section]` tables)", Scenario, ""),
    ("Planner (`auvlab plan --config`, top-level keys)", PlannerSettings, ""),
    ("Sweep (`auvlab sweep --config`): `[sweep]`", SweepHeader, "sweep"),
    ("Sweep: `[metrics]`", MetricSettings, "metrics"),
]


def _value(v: object) -> str:
    if isinstance(v, float):
        if math.isinf(v):
            return "inf"
        for name, k in (("pi/4", math.pi / 4), ("pi/2", math.pi / 2), ("-pi/2", -math.pi / 2)):
            if math.isclose(v, k):
                return f"{v:.6g} ({name})"
        return f"{v:.6g}"
    if isinstance(v, tuple) and len(v) > 4:
        return f"{len(v)} points"
    if hasattr(type(v), "__dataclass_fields__"):
        return f"see `{type(v).__name__}`"
    return f"`{v!r}`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _row(path: str, spec: Spec, default: object) -> str:
    return (f"| `{path}` | {_cell(_value(default))} | {_cell(spec.unit)} | "
            f"{_cell(spec.allowed())} | {_cell(spec.doc)} | {_cell(spec.source)} |")


def render() -> str:
    lines = [
        "# Parameters",
        "",
        "Every setting of auvlab, with its default, unit, accepted values, meaning and",
        "source. Generated from the settings schema (`auvlab.settings.schema.setting()`",
        "metadata on the dataclass fields) by `python docs/scripts/gen_parameters.py`;",
        "a test fails when this page is stale. The TOML path is the first column.",
        "Units are written as in FMI (`.` multiplies). Relations between fields",
        "(Nc <= Np, Q_min <= Q_max, T1, T2 > run.guidance_period, added mass, fin",
        "moments, run.duration >= run.guidance_period) are checked beside the ranges.",
        "",
    ]
    for title, cls, prefix in TREES:
        lines += [f"## {title}", "", "| setting | default | unit | accepted | meaning | "
                  "source |", "|---|---|---|---|---|---|"]
        for path, spec, default in iter_settings(cls, prefix):
            lines.append(_row(path, spec, default))
            if spec.kind == "points" and spec.item is not None:
                for ipath, ispec, idefault in iter_settings(spec.item, path + "[i]"):
                    lines.append(_row(ipath, ispec, idefault))
        lines.append("")
    lines += ["## Budgets", "",
              "Settings that scale memory or run time are refused before any work when the "
              "job would exceed these budgets (`auvlab.settings.budgets`); the message "
              "names the field and the budget.", "",
              "| constant | value | meaning |", "|---|---|---|"]
    source = inspect.getsource(budgets).splitlines()
    for name, value in vars(budgets).items():
        if name.isupper() and isinstance(value, int | float):
            at = next(i for i, line in enumerate(source) if line.startswith(f"{name} = "))
            doc: list[str] = []
            while at > 0 and source[at - 1].startswith("#:"):
                at -= 1
                doc.insert(0, source[at][2:].strip())
            shown = f"{value:,}" if isinstance(value, int) else f"{value:g}"
            lines.append(f"| `{name}` | {shown} | {_cell(' '.join(doc) or 'derived')} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/parameters.md")
    out.write_text(render(), encoding="utf-8")


if __name__ == "__main__":
    main()
