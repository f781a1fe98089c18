"""Distributions of a sweep: a Markdown summary and box plots, MPC and LOS side by side.

Statistics use the ``ok`` rows with a finite value. The paired reduction of a metric is, for
each environment (``setting_id``) run with both variants, ``reduction_percent(mpc, los) =
100 (1 - mpc / los)`` ([`auvlab.results.metrics`][auvlab.results.metrics]), summarised by
its median and IQR over environments, with the share of environments where MPC is lower.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvlab.results.io import remove_stale, save_figure, write_text
from auvlab.results.metrics import reduction_percent
from auvlab.studies.sweep.table import parse_float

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

SUMMARY_FILE = "summary.md"
DISTRIBUTIONS_FILE = "distributions.png"
ROBUSTNESS_FILE = "robustness.png"
#: Every file the report writes into the sweep folder.
REPORT_FILES: tuple[str, ...] = (SUMMARY_FILE, DISTRIBUTIONS_FILE, ROBUSTNESS_FILE)


def variants_of(rows: Rows) -> list[str]:
    """Variant labels in order of first appearance."""
    return list(dict.fromkeys(r["variant"] for r in rows if "variant" in r))


def _law(rows: Rows, variant: str) -> str:
    return next((r.get("guidance.law", "") for r in rows if r.get("variant") == variant), "")


def values(rows: Rows, variant: str, metric: str) -> np.ndarray:
    """Finite values of ``metric`` over the ok rows of ``variant``."""
    v = np.array([parse_float(r.get(metric)) for r in rows
                  if r.get("variant") == variant and r.get("status") == "ok"], dtype=float)
    return np.asarray(v[np.isfinite(v)])


def paired_reductions(rows: Rows, mpc: str, los: str, metric: str) -> np.ndarray:
    """100 (1 - mpc / los) per environment run with both variants (finite ones)."""
    by: dict[str, dict[str, float]] = {}
    for r in rows:
        if r.get("status") == "ok" and r.get("variant") in (mpc, los):
            by.setdefault(r["setting_id"], {})[r["variant"]] = parse_float(r.get(metric))
    red = [reduction_percent(p[mpc], p[los]) for p in by.values() if mpc in p and los in p]
    a = np.array(red, dtype=float)
    return np.asarray(a[np.isfinite(a)])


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
    return "\n".join(lines) + "\n" + robustness_markdown(rows)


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
    """Write ``summary.md`` and, unless ``figures=False``, ``distributions.png`` and (when
    an axis of the robustness study varies) ``robustness.png`` into ``out``; return the
    paths written.

    A figure of an earlier report that this one does not draw is deleted
    ([`remove_stale_report()`][auvlab.studies.sweep.report.remove_stale_report]), so the
    folder never shows figures of another table.
    """
    out = Path(out)
    paths = [write_text(out / SUMMARY_FILE, summary_markdown(rows))]
    if figures:
        fig = distribution_figure(rows)
        paths.append(save_figure(fig, out / DISTRIBUTIONS_FILE, dpi=120))
        if robustness_table(rows):
            paths.append(save_figure(robustness_figure(rows), out / ROBUSTNESS_FILE, dpi=100))
    remove_stale_report(out, keep=[p.name for p in paths])
    return paths


def remove_stale_report(out: str | Path, keep: Sequence[str] = ()) -> list[str]:
    """Delete the report files ([`REPORT_FILES`][auvlab.studies.sweep.report.REPORT_FILES])
    in ``out`` whose name is not in ``keep``: left by an earlier run, they describe another
    table. Returns the names deleted."""
    return remove_stale(out, REPORT_FILES, keep)


# ----------------------------------------------------------------------------- robustness
#: Axes of the robustness study: parameter column -> label.
ROBUSTNESS_AXES: dict[str, str] = {
    "waves.height": "wave height H (m)",
    "waves.period": "wave period T (s)",
    "plant.hydro_scale": "model-uncertainty scale (plant / model)",
}
#: A case succeeds when it ran, did not diverge and its worst |y_e|, |z_e| over the
#: metric window stayed within this many metres.
SUCCESS_ERROR = 1.0
Z95 = 1.959963984540054  # the 97.5 % quantile of the standard normal


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion (95 % for the default z); (nan, nan) if n = 0.

    centre = (p + z^2 / 2n) / (1 + z^2 / n),
    half = z / (1 + z^2 / n) sqrt(p (1 - p) / n + z^2 / 4n^2).
    """
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    d = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z / d * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n))
    # the interval holds p (exactly 0 or 1 at p = 0 or 1), which the rounding of
    # centre -/+ half can miss by an ulp
    return min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half))


def t_interval(values: np.ndarray, level: float = 0.95,
               lower_bound: float = -math.inf) -> tuple[float, float, float]:
    """Mean and Student-t confidence interval (mean +- t_{n-1} s / sqrt(n)); the interval
    is (nan, nan) below two values.

    ``lower_bound``: the least value the mean can take (0 for an RMS or a mean square);
    the interval is cut there. The true mean lies above it, so the cut interval covers it
    whenever the whole one does: the coverage is kept, and a few skewed values no longer
    give a mean square an interval reaching below zero."""
    from scipy.stats import t as student_t

    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(a))
    if a.size < 2:
        return mean, math.nan, math.nan
    half = float(student_t.ppf(0.5 + level / 2, a.size - 1) * np.std(a, ddof=1)
                 / math.sqrt(a.size))
    return mean, max(mean - half, lower_bound), mean + half


def succeeded(row: Mapping[str, str]) -> bool:
    """Ran, did not diverge, worst windowed |y_e| and |z_e| within SUCCESS_ERROR."""
    if row.get("status") != "ok" or row.get("stop_reason", "").startswith("diverged"):
        return False
    worst = max(parse_float(row.get("max_abs_window_y_e")),
                parse_float(row.get("max_abs_window_z_e")))
    return bool(math.isfinite(worst) and worst <= SUCCESS_ERROR)


def _edges(rows: Rows, axis: str, n_bins: int) -> np.ndarray | None:
    x = np.array([parse_float(r.get(axis)) for r in rows])
    x = x[np.isfinite(x)]
    if x.size == 0 or np.ptp(x) == 0:
        return None
    return np.linspace(float(x.min()), float(x.max()), n_bins + 1)


def robustness_table(rows: Rows, n_bins: int = 4) -> list[dict[str, Any]]:
    """Per varied axis, equal-width bin and variant: n, success share with its Wilson
    95 % interval, and the mean with a t 95 % interval of the RMS cross-track error
    (rms_window_y_e), the RMS vertical error (rms_window_z_e) and the rudder mean square
    (ms_delta_r) over every ok case of the bin."""
    out: list[dict[str, Any]] = []
    vs = variants_of(rows)
    for axis in ROBUSTNESS_AXES:
        edges = _edges(rows, axis, n_bins)
        if edges is None:
            continue
        for b in range(n_bins):
            lo, hi = float(edges[b]), float(edges[b + 1])
            for v in vs:
                sel = [r for r in rows if r.get("variant") == v and (
                    lo <= parse_float(r.get(axis)) < hi or
                    (b == n_bins - 1 and parse_float(r.get(axis)) == hi))]
                k = sum(succeeded(r) for r in sel)
                ok = [r for r in sel if r.get("status") == "ok"]
                entry: dict[str, Any] = {"axis": axis, "bin": (lo, hi), "variant": v,
                                            "n": len(sel), "successes": k,
                                            "success": k / len(sel) if sel else math.nan,
                                            "success_ci": wilson_interval(k, len(sel))}
                for m in ("rms_window_y_e", "rms_window_z_e", "ms_delta_r"):  # all >= 0
                    entry[m] = t_interval(np.array([parse_float(r.get(m)) for r in ok]),
                                          lower_bound=0.0)
                out.append(entry)
    return out


def robustness_markdown(rows: Rows, n_bins: int = 4) -> str:
    """The robustness section of summary.md (empty when no axis varies)."""
    table = robustness_table(rows, n_bins)
    if not table:
        return ""
    vs = variants_of(rows)
    lines = ["", "## Robustness against the sea and the model", "",
             f"Success = the case ran, did not diverge, and max |y_e|, |z_e| over the metric "
             f"window stayed <= {SUCCESS_ERROR:g} m; share with its Wilson 95 % interval. "
             "Means over the ok cases of the bin with a Student-t 95 % interval "
             "(mean +- t s / sqrt(n), cut at 0: the quantities are non-negative). "
             "Equal-width bins of each sampled parameter; "
             "the other parameters vary within each bin.", ""]
    for axis, label in ROBUSTNESS_AXES.items():
        part = [e for e in table if e["axis"] == axis]
        if not part:
            continue
        lines += [f"### {label}", "",
                  "| bin | quantity | " + " | ".join(vs) + " |", "|---|---|" + "---|" * len(vs)]
        bins = list(dict.fromkeys(e["bin"] for e in part))
        empty = [b for b in bins if all(e["n"] == 0 for e in part if e["bin"] == b)]
        for lo_hi in bins:
            if lo_hi in empty:
                continue
            cells = {e["variant"]: e for e in part if e["bin"] == lo_hi}
            name = f"{lo_hi[0]:.3g}-{lo_hi[1]:.3g}"
            row = [f"{_fmt(cells[v]['success'])} [{_fmt(cells[v]['success_ci'][0])}, "
                   f"{_fmt(cells[v]['success_ci'][1])}] (n={cells[v]['n']})" for v in vs]
            lines.append(f"| {name} | success | " + " | ".join(row) + " |")
            for m, text in (("rms_window_y_e", "RMS y_e (m)"),
                            ("rms_window_z_e", "RMS z_e (m)"),
                            ("ms_delta_r", "MS delta_r (rad^2)")):
                row = []
                for v in vs:
                    mean, lo, hi = cells[v][m]
                    row.append(f"{_fmt(mean)} [{_fmt(lo)}, {_fmt(hi)}]")
                lines.append(f"| {name} | {text} | " + " | ".join(row) + " |")
        if empty:
            lines += ["", f"{len(empty)} of {len(bins)} bins held no case and are left out."]
        lines.append("")
    return "\n".join(lines)


def robustness_figure(rows: Rows, n_bins: int = 4) -> object:
    """Success share, RMS y_e and rudder mean square against each varied axis, one line
    per variant with 95 % intervals (Wilson; Student t)."""
    from matplotlib.figure import Figure

    table = robustness_table(rows, n_bins)
    axes_used = [a for a in ROBUSTNESS_AXES if any(e["axis"] == a for e in table)]
    vs = variants_of(rows)
    ncol = max(1, len(axes_used))
    fig = Figure(figsize=(4.2 * ncol, 9.0))
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.07, top=0.93, wspace=0.3, hspace=0.35)
    grid = fig.subplots(3, ncol, squeeze=False)
    quantities = (("success", "success share"), ("rms_window_y_e", "RMS y_e (m)"),
                  ("ms_delta_r", "MS delta_r (rad^2)"))
    for j, axis in enumerate(axes_used):
        for i, (q, ylabel) in enumerate(quantities):
            ax = grid[i][j]
            for k, v in enumerate(vs):
                part = [e for e in table if e["axis"] == axis and e["variant"] == v]
                x = np.array([(e["bin"][0] + e["bin"][1]) / 2 for e in part])
                width = (part[0]["bin"][1] - part[0]["bin"][0]) if part else 0.0
                x = x + (k - (len(vs) - 1) / 2) * 0.06 * width
                if q == "success":
                    y = np.array([e["success"] for e in part], dtype=float)
                    lo = np.array([e["success_ci"][0] for e in part], dtype=float)
                    hi = np.array([e["success_ci"][1] for e in part], dtype=float)
                else:
                    trip = np.array([e[q] for e in part], dtype=float)
                    y, lo, hi = trip[:, 0], trip[:, 1], trip[:, 2]
                err = np.vstack([np.where(np.isfinite(lo), y - lo, 0.0),
                                 np.where(np.isfinite(hi), hi - y, 0.0)])
                ax.errorbar(x, y, yerr=err, marker="o", ms=3, capsize=3, label=v)
            if i == 2:
                ax.set_xlabel(ROBUSTNESS_AXES[axis])
            if j == 0:
                ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
    if axes_used:
        grid[0][0].legend(fontsize=8)
    fig.suptitle("Robustness: 95 % intervals (Wilson for the success share, Student t for "
                 "means)")
    return fig
