"""The paper's cascade (Fig. 1 and Sec. 4) drawn as a block diagram.

[`cascade_diagram()`][auvlab.teaching.diagrams.cascade_diagram] draws, left to right, the
planned path, the Serret-Frenet errors (20)-(25), the virtual target with its observer
(26)-(30), the guidance law (MPC (31)-(43) or LOS), the ADSMC dynamic controllers
(44)-(55) and the REMUS 100 plant (15)-(18) with the waves, and the feedback of the
vehicle's pose. The lesson that teaches one block highlights it.
"""

from __future__ import annotations

from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Rectangle

#: Block key -> (x centre, y centre, label). Coordinates in a 0-14.6 by 0-6.3 box.
BLOCKS: dict[str, tuple[float, float, str]] = {
    "path": (1.0, 4.0, "planned path\nspline (1)-(8)\nIPSO (9)-(14)"),
    "errors": (4.3, 4.0, "Serret-Frenet\nerrors (20)-(25)"),
    "target": (3.9, 1.55, "virtual target\n+ observer\n(26)-(30)"),
    "guidance": (7.6, 4.0, "guidance\nMPC (31)-(43)\nor LOS"),
    "adsmc": (10.6, 4.0, "ADSMC\n(44)-(55)"),
    "plant": (13.5, 4.0, "REMUS 100\n(15)-(18)"),
    "waves": (13.5, 5.75, r"waves  $\nu_w$"),
}
_W, _H = 1.8, 1.1
_LINE = "#1f3b63"


def _size(key: str) -> tuple[float, float]:
    return (_W, 0.5) if key == "waves" else (_W, _H)


def cascade_diagram(highlight: tuple[str, ...] | str = (),
                    figsize: tuple[float, float] = (11.0, 4.8)) -> Figure:
    """The cascade of the paper as a figure; blocks named in ``highlight`` are coloured.

    Block keys: ``path``, ``errors``, ``target``, ``guidance``, ``adsmc``, ``plant``,
    ``waves``.
    """
    marked = (highlight,) if isinstance(highlight, str) else tuple(highlight)
    unknown = set(marked) - set(BLOCKS)
    if unknown:
        raise ValueError(f"unknown block(s) {sorted(unknown)}; known: {sorted(BLOCKS)}")
    fig = Figure(figsize=figsize)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(-0.1, 14.6)
    ax.set_ylim(-0.3, 6.3)
    ax.set_axis_off()

    # the two halves of the cascade (Sec. 4): kinematic and dynamic controller
    ax.add_patch(Rectangle((2.75, 0.6), 5.95, 4.25, fill=False, ls="--", ec="0.45", lw=1.0))
    ax.text(2.85, 0.67, "kinematic controller", fontsize=9, color="0.35", va="bottom")
    ax.add_patch(Rectangle((9.5, 3.05), 2.2, 1.8, fill=False, ls="--", ec="0.45", lw=1.0))
    ax.text(9.6, 3.1, "dynamic controller", fontsize=9, color="0.35", va="bottom")

    for key, (x, y, label) in BLOCKS.items():
        w, h = _size(key)
        colour = "#ffd27f" if key in marked else ("#e8f0fa" if key != "waves" else "white")
        ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h,
                                    boxstyle="round,pad=0.04,rounding_size=0.12",
                                    fc=colour, ec=_LINE, lw=1.8 if key in marked else 1.1))
        ax.text(x, y, label, ha="center", va="center", fontsize=9.5)

    def arrow(a: tuple[float, float], b: tuple[float, float]) -> None:
        ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=13, lw=1.2,
                                     color=_LINE, shrinkA=0, shrinkB=0))

    def forward(src: str, dst: str, text: str) -> None:
        a = (BLOCKS[src][0] + _W / 2, 4.2)
        b = (BLOCKS[dst][0] - _W / 2, 4.2)
        arrow(a, b)
        ax.text((a[0] + b[0]) / 2, 4.3, text, ha="center", va="bottom", fontsize=9.5)

    forward("path", "errors", "$P_P$\n" + r"$\theta_F, \psi_F$")
    forward("errors", "guidance", "$y_e, z_e$\n" + r"$\theta_e, \psi_e$")
    forward("guidance", "adsmc", r"$\theta_{ed}$" + "\n" + r"$\psi_{ed}$")
    forward("adsmc", "plant", r"$X_\tau$" + "\n" + r"$\delta_s, \delta_r$")
    arrow((13.5, 5.5), (13.5, 4.0 + _H / 2))
    # errors <-> virtual target
    x_t, y_t = BLOCKS["target"][:2]
    arrow((x_t - 0.3, 4.0 - _H / 2), (x_t - 0.3, y_t + _H / 2))
    ax.text(x_t - 0.4, 2.75, "$x_e$", ha="right", fontsize=9.5)
    arrow((x_t + 0.3, y_t + _H / 2), (x_t + 0.3, 4.0 - _H / 2))
    ax.text(x_t + 0.4, 2.75, r"$u_F,\ \dot\omega$", ha="left", fontsize=9.5)
    # feedback of the measured pose and velocities
    x_fb = BLOCKS["errors"][0] + _W / 2 + 0.55
    ax.plot([13.5, 13.5, x_fb, x_fb], [4.0 - _H / 2, 0.1, 0.1, 3.75], color=_LINE, lw=1.2)
    arrow((x_fb, 3.75), (BLOCKS["errors"][0] + _W / 2, 3.75))
    arrow((10.6, 0.1), (10.6, 4.0 - _H / 2))
    ax.text(12.05, 0.17, r"measured $\eta = [\xi, \eta, \zeta, \theta, \psi]$" + "\n"
            + r"$\nu_r = [u_r, v_r, w_r, q, r]$", ha="center", va="bottom", fontsize=9)
    return fig
