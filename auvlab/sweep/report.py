"""Distributions of a sweep: a Markdown summary and box plots, MPC and LOS side by side.

Statistics use the ``ok`` rows with a finite value. The paired reduction of a metric is,
for each environment (``setting_id``) run with both variants,
``reduction_percent(mpc, los) = 100 (1 - mpc / los)`` ([`auvlab.metrics`][auvlab.metrics]),
summarised
by its median and IQR over environments, with the share of environments where MPC is lower.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from auvlab.io import save_figure, write_text
from auvlab.metrics import reduction_percent
from auvlab.sweep.table import parse_float

#: Metrics of the summary table, with a short description.
SUMMARY_METRICS: dict[str, str] = {
    "ms_delta_s": "mean square of delta_s (rad^2)",
    "ms_delta_r": "mean square of delta_r (rad^2)",
    "is_delta_s": "integral of delta_s^2 (rad^2 s)",
    "is_delta_r": "integral of delta_r^2 (rad^2 s)",
    "rms_window_y_e": "RMS of y_e (m)",
    "rms_window_z_e": "RMS of z_e (m)",
    "rms_window_psi_e": "RMS of psi_e (rad)",
    "propulsive_energy": "integral of X_tau u_r (J)",
}
#: Metrics of the box-plot figure.
FIGURE_METRICS: tuple[str, ...] = (
    "ms_delta_s", "ms_delta_r", "rms_window_y_e", "rms_window_z_e", "propulsive_energy",
    "is_delta_r",
)

Rows = Sequence[Mapping[str, str]]


def variants_of(rows: Rows) -> list[str]:
    """Variant labels in order of first appearance."""
    return list(dict.fromkeys(r["variant"] for r in rows if "variant" in r))


def _law(rows: Rows, variant: str) -> str:
    return next((r.get("guidance.law", "") for r in rows if r.get("variant") == variant), "")


def values(rows: Rows, variant: str, metric: str) -> np.ndarray:
    """Finite values of ``metric`` over the ok rows of ``variant``."""
    v = np.array([parse_float(r.get(metric)) for r in rows
                  if r.get("variant") == variant and r.get("status") == "ok"], dtype=float)
    return v[np.isfinite(v)]


def paired_reductions(rows: Rows, mpc: str, los: str, metric: str) -> np.ndarray:
    """100 (1 - mpc / los) per environment run with both variants (finite ones)."""
    by: dict[str, dict[str, float]] = {}
    for r in rows:
        if r.get("status") == "ok" and r.get("variant") in (mpc, los):
            by.setdefault(r["setting_id"], {})[r["variant"]] = parse_float(r.get(metric))
    red = [reduction_percent(p[mpc], p[los]) for p in by.values() if mpc in p and los in p]
    a = np.array(red, dtype=float)
    return a[np.isfinite(a)]


def _fmt(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{x:.4g}"


def _median_iqr(a: np.ndarray) -> str:
    if a.size == 0:
        return "-"
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return f"{_fmt(med)} [{_fmt(q1)}, {_fmt(q3)}]"


def comparisons(rows: Rows) -> list[tuple[str, str]]:
    """(MPC variant, LOS variant) pairs to compare."""
    vs = variants_of(rows)
    mpcs = [v for v in vs if _law(rows, v) == "mpc"]
    loss = [v for v in vs if _law(rows, v) == "los"]
    return [(m, l_) for m in mpcs for l_ in loss]


def summary_markdown(rows: Rows, metrics: Mapping[str, str] | None = None) -> str:
    """The summary table: per variant median [IQR] of each metric, then the paired
    MPC-vs-LOS reduction in percent, median [IQR] and how often MPC is lower."""
    metrics = SUMMARY_METRICS if metrics is None else metrics
    vs = variants_of(rows)
    n_env = len({r["setting_id"] for r in rows if "setting_id" in r})
    n_err = sum(1 for r in rows if r.get("status") != "ok")
    diverged = sum(1 for r in rows if r.get("stop_reason", "").startswith("diverged"))
    lines = ["# Sweep summary", "",
             f"{len(rows)} cases, {n_env} environments, variants: {', '.join(vs)}; "
             f"{n_err} failed, {diverged} diverged.", "",
             "## Distributions (median [25 %, 75 %] over ok cases)", "",
             "| metric | " + " | ".join(vs) + " |",
             "|---|" + "---|" * len(vs)]
    for m, desc in metrics.items():
        cells = [_median_iqr(values(rows, v, m)) for v in vs]
        lines.append(f"| `{m}` {desc} | " + " | ".join(cells) + " |")
    pairs = comparisons(rows)
    if pairs:
        lines += ["", "## Paired reduction, 100 (1 - MPC / LOS) % per environment",
                  "", "median [25 %, 75 %], and the share of environments where MPC is lower",
                  "", "| metric | " + " | ".join(f"{m} vs {l_}" for m, l_ in pairs) + " |",
                  "|---|" + "---|" * len(pairs)]
        for m in metrics:
            cells = []
            for mpc, los in pairs:
                red = paired_reductions(rows, mpc, los, m)
                wins = f"{int(np.sum(red > 0))}/{red.size}" if red.size else "0/0"
                cells.append(f"{_median_iqr(red)} ({wins})")
            lines.append(f"| `{m}` | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def distribution_figure(rows: Rows, metrics: Sequence[str] = FIGURE_METRICS) -> object:
    """Box plots of ``metrics``, one panel each, one box per variant (object API)."""
    from matplotlib.figure import Figure

    vs = variants_of(rows)
    ncol = min(3, len(metrics))
    nrow = math.ceil(len(metrics) / ncol)
    fig = Figure(figsize=(4.0 * ncol, 3.2 * nrow))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.08, top=0.88, wspace=0.35, hspace=0.4)
    axes = np.atleast_1d(fig.subplots(nrow, ncol)).ravel()
    for ax, m in zip(axes, metrics, strict=False):
        data = [values(rows, v, m) for v in vs]
        shown = [(v, d) for v, d in zip(vs, data, strict=True) if d.size]
        if shown:
            ax.boxplot([d for _, d in shown], tick_labels=[v for v, _ in shown],
                       showmeans=True)
        ax.set_title(SUMMARY_METRICS.get(m, m), fontsize=9)
        ax.set_ylabel(m, fontsize=8)
        ax.grid(True, axis="y", alpha=0.3)
    for ax in axes[len(metrics):]:
        ax.set_visible(False)
    fig.suptitle(f"Sweep: {len({r.get('setting_id') for r in rows})} environments")
    return fig


def write_report(out: str | Path, rows: Rows, *, figures: bool = True) -> list[Path]:
    """Write ``summary.md`` and (unless ``figures=False``) ``distributions.png`` into
    ``out``; return the paths."""
    out = Path(out)
    paths = [write_text(out / "summary.md", summary_markdown(rows))]
    if figures:
        fig = distribution_figure(rows)
        paths.append(save_figure(fig, out / "distributions.png", dpi=120))
    return paths
