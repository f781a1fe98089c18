"""Figures in the layout of the paper's Fig. 3 and Fig. 4, panels (a)-(r).

Built with matplotlib's object API (no pyplot state, no ``show``): callers save them with
[`auvlab.results.io.save_figure()`][auvlab.results.io.save_figure]. Margins and gaps are
fixed fractions of the figure (no constrained layout: its solver was about half the cost
of saving a figure).

Drawing cost. Saving a Fig. 3-style figure is mostly text: the tick labels of its 18
panels are laid out and rasterised on every draw. The time-series panels therefore ask
for at most 5 ticks on t and 4 on the signal axis (matplotlib's default asks for up to
10), which cuts the save time by about 30 % and leaves every panel readable; these are
the reproduction's working figures, the lessons draw their own.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from auvlab.model.path import NaturalCubicSpline
from auvlab.results.trajectory import Trajectory

# (panel letter, signal, y label, scale) for the time-series panels (d)-(r)
TIME_PANELS: tuple[tuple[str, str, str, float], ...] = (
    ("d", "x_e", "x_e (m)", 1.0),
    ("e", "y_e", "y_e (m)", 1.0),
    ("f", "z_e", "z_e (m)", 1.0),
    ("g", "theta_e", "theta_e (deg)", 180 / np.pi),
    ("h", "psi_e", "psi_e (deg)", 180 / np.pi),
    ("i", "theta_ed", "theta_ed (deg)", 180 / np.pi),
    ("j", "psi_ed", "psi_ed (deg)", 180 / np.pi),
    ("k", "k_theta", "k_theta, k_psi (deg)", 180 / np.pi),
    ("l", "u_r", "u_r (m/s)", 1.0),
    ("m", "u_F", "u_F (m/s)", 1.0),
    ("n", "v_r", "v_r (m/s)", 1.0),
    ("o", "w_r", "w_r (m/s)", 1.0),
    ("p", "n_p", "n_p (rpm)", 1.0),
    ("q", "delta_s", "delta_s (deg)", 180 / np.pi),
    ("r", "delta_r", "delta_r (deg)", 180 / np.pi),
)

_STYLES = ("-", "--", "-.", ":")
#: Most ticks on the time axis and on the signal axis of a time-series panel.
TIME_TICKS, SIGNAL_TICKS = 5, 4


def case_figure(trajectories: Mapping[str, Trajectory], path: NaturalCubicSpline,
                title: str = "") -> Figure:
    """Fig. 3/4-style figure: (a) 3-D view, (b) horizontal plane, (c) vertical plane
    (depth along track), then the 15 time series (d)-(r), every case overlaid."""
    fig = Figure(figsize=(16, 19))
    grid = fig.add_gridspec(6, 3, left=0.05, right=0.985, bottom=0.03,
                            top=0.945 if title else 0.975, wspace=0.24, hspace=0.42)
    sig = np.linspace(0.0, path.sigma_end, 400)
    ref = path.position(sig)
    labels = list(trajectories)

    ax3 = fig.add_subplot(grid[0, 0], projection="3d")
    ax3.plot(ref[:, 0], ref[:, 1], ref[:, 2], "k-", lw=2.5, alpha=0.4, label="path")
    axh = fig.add_subplot(grid[0, 1])
    axh.plot(ref[:, 0], ref[:, 1], "k-", lw=2.5, alpha=0.4, label="path")
    axv = fig.add_subplot(grid[0, 2])
    axv.plot(ref[:, 0], ref[:, 2], "k-", lw=2.5, alpha=0.4, label="path")
    for i, name in enumerate(labels):
        tr = trajectories[name]
        ls = _STYLES[i % len(_STYLES)]
        ax3.plot(tr["xi"], tr["eta"], tr["zeta"], ls, lw=1.2, label=name)
        axh.plot(tr["xi"], tr["eta"], ls, lw=1.2, label=name)
        axv.plot(tr["xi"], tr["zeta"], ls, lw=1.2, label=name)
    ax3.invert_zaxis()
    # titles at a fixed height (y=1): matplotlib then skips re-placing them per draw
    ax3.set(xlabel="xi (m)", ylabel="eta (m)", zlabel="zeta (m)")
    ax3.set_title("(a) 3-D", y=1.0)
    axh.set(xlabel="xi (m)", ylabel="eta (m)", aspect="equal")
    axh.set_title("(b) horizontal plane", y=1.0)
    axv.invert_yaxis()
    axv.set(xlabel="xi (m)", ylabel="zeta, depth (m)")
    axv.set_title("(c) vertical plane", y=1.0)
    axh.legend(fontsize=8)
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis, axh.xaxis, axh.yaxis, axv.xaxis,
                 axv.yaxis):
        axis.set_major_locator(MaxNLocator(SIGNAL_TICKS))

    for j, (letter, signal, ylabel, scale) in enumerate(TIME_PANELS):
        ax = fig.add_subplot(grid[1 + j // 3, j % 3])
        for i, name in enumerate(labels):
            tr = trajectories[name]
            ls = _STYLES[i % len(_STYLES)]
            ax.plot(tr.t, tr[signal] * scale, ls, lw=1.0, label=name)
            if signal == "k_theta":
                ax.plot(tr.t, tr["k_psi"] * scale, ls, lw=0.8, alpha=0.6)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.xaxis.set_major_locator(MaxNLocator(TIME_TICKS))
        ax.yaxis.set_major_locator(MaxNLocator(SIGNAL_TICKS))
        ax.set(xlabel="t (s)", ylabel=ylabel)
        ax.set_title(f"({letter}) {signal}", y=1.0)
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


def rudder_bar_figure(stats: Mapping[str, Mapping[str, float]], title: str = "") -> Figure:
    """Bar chart of the rudder mean square and integral of square per case."""
    fig = Figure(figsize=(10, 4))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.2, top=0.86 if title else 0.94,
                        wspace=0.28)
    names = list(stats)
    x = np.arange(len(names))
    for k, (key, label) in enumerate((("ms", "mean square (rad^2)"),
                                      ("is", "integral of square (rad^2 s)"))):
        ax = fig.add_subplot(1, 2, k + 1)
        ax.bar(x - 0.2, [stats[n][f"{key}_delta_s"] for n in names], 0.4, label="delta_s")
        ax.bar(x + 0.2, [stats[n][f"{key}_delta_r"] for n in names], 0.4, label="delta_r")
        ax.set_xticks(x, names, rotation=20)
        ax.set(ylabel=label)
        ax.legend()
        ax.set_title("")
    if title:
        fig.suptitle(title)
    return fig
