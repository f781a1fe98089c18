"""Fig. 2-style figure of planned paths (matplotlib ``Figure`` API only; safe under Agg).

Four panels: a 3-D view of the paths over the seabed surface (58), the horizontal plane
over depth contours, the curvature along each path against c_max, and the best-fitness
history of every run (eq. 14).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from auvlab.planning.fitness import sample_paths
from auvlab.planning.planner import PlanResult
from auvlab.settings.planner import PlannerSettings

FloatArray = NDArray[np.float64]


def _grid(settings: PlannerSettings, results: Sequence[PlanResult],
          n: int = 121) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Mesh (xi, eta) covering the paths and the paper's 100 m x 100 m box, and zeta_e (58)."""
    pts = np.concatenate([r.waypoints for r in results] + [
        np.array([settings.start, settings.end])])
    lo, hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
    pad = 0.05 * (hi - lo).max() + 1.0
    xi = np.linspace(min(lo[0] - pad, 0.0), max(hi[0] + pad, 100.0), n)
    eta = np.linspace(min(lo[1] - pad, -100.0), max(hi[1] + pad, 0.0), n)
    X, Y = np.meshgrid(xi, eta)
    return X, Y, settings.seabed.depth(X, Y)


def plot_plans(results: Sequence[PlanResult], settings: PlannerSettings,
               title: str | None = None, highlight: PlanResult | None = None) -> Figure:
    """Figure of ``results`` (e.g. the runs of [`plan_many()`][auvlab.planning.planner.plan_many]).

    ``highlight`` (default: the lowest fitness) is drawn thicker and labelled.
    """
    if not results:
        raise ValueError("nothing to plot")
    best = highlight or min(results, key=lambda r: r.fitness)
    fig = Figure(figsize=(13, 9.5))  # fixed margins: constrained layout was ~half the save
    fig.subplots_adjust(left=0.06, right=0.97, bottom=0.06, top=0.92, wspace=0.22,
                        hspace=0.28)
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    axh = fig.add_subplot(2, 2, 2)
    axc = fig.add_subplot(2, 2, 3)
    axf = fig.add_subplot(2, 2, 4)
    X, Y, Z = _grid(settings, results)
    ax3.plot_surface(X, Y, Z, cmap="terrain_r", alpha=0.3, linewidth=0, antialiased=False,
                     rcount=60, ccount=60, zorder=1)
    cs = axh.contourf(X, Y, Z, levels=np.linspace(min(Z.min(), -4.0), 10.0, 15),
                      cmap="terrain_r")
    depth = settings.start[2]
    axh.contour(X, Y, Z, levels=[depth], colors="k", linewidths=1.2)
    fig.colorbar(cs, ax=axh, label="seabed depth zeta_e (m)")
    d = settings.dense_d_omega
    for i, r in enumerate(results):
        pos, kappa = sample_paths(r.waypoints, d)
        is_best = r is best
        lw, alpha = (2.4, 1.0) if is_best else (1.0, 0.6)
        label = (f"best: seed {r.seed}, F = {r.fitness:.1f}" if is_best
                 else (f"seed {r.seed}" if len(results) <= 8 else None))
        color = "C3" if is_best else f"C{i % 10}"
        ax3.plot(pos[:, 0], pos[:, 1], pos[:, 2], color=color, lw=1.5 * lw, alpha=alpha,
                 zorder=10)
        axh.plot(pos[:, 0], pos[:, 1], color=color, lw=lw, alpha=alpha, label=label)
        axh.plot(r.waypoints[:, 0], r.waypoints[:, 1], "o", color=color, ms=3)
        sigma = np.linspace(0.0, r.waypoints.shape[0] - 1, pos.shape[0])
        axc.plot(sigma, kappa, color=color, lw=lw, alpha=alpha)
        axf.plot(np.arange(1, r.history.size + 1), r.history, color=color, lw=lw * 0.7,
                 alpha=alpha)
    ax3.set(xlabel="xi (m)", ylabel="eta (m)", zlabel="zeta (m)")
    ax3.set_zlim(10.0, min(float(Z.min()), 0.0))  # depth positive down
    ax3.view_init(elev=50, azim=-60)
    axh.set(xlabel="xi (m)", ylabel="eta (m)", aspect="equal",
            title=f"horizontal plane; black: seabed at the path depth {depth:g} m")
    axh.legend(loc="lower left", fontsize=7)
    axc.axhline(settings.c_max, color="k", ls="--", label=f"c_max = {settings.c_max:g} 1/m")
    axc.set(xlabel="spline parameter sigma = k + omega", ylabel="curvature (1/m)",
            title="curvature along the paths")
    axc.legend(loc="upper right", fontsize=8)
    axf.set(xlabel="generation", ylabel="best fitness F (14)", yscale="log",
            title=f"{settings.method.upper()}: fitness of {len(results)} run(s)")
    axf.grid(True, which="both", alpha=0.3)
    fig.suptitle(title or f"IPSO-SP path planning ({settings.method}, init {settings.init})")
    return fig
