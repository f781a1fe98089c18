"""How lesson figures look and where lessons save them.

Figures are sized for a notebook column (about 8 in wide) with fonts that stay readable
when a lecture projects them; every lesson calls
[`use_lesson_style()`][auvlab.teaching.style.use_lesson_style] once and saves figures
with [`save()`][auvlab.teaching.style.save].
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib as mpl

if TYPE_CHECKING:  # the Literal of valid rcParams keys in matplotlib's stubs
    from matplotlib.typing import RcKeyType

LESSON_RC: dict[RcKeyType, Any] = {
    "figure.figsize": (8.0, 4.5),
    "figure.dpi": 100,
    "savefig.dpi": 130,
    "savefig.bbox": "tight",
    "font.size": 11,
    "axes.titlesize": 12,
    "axes.labelsize": 11,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "legend.fontsize": 9.5,
    "legend.framealpha": 0.85,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.6,
}
"""Matplotlib settings of every lesson figure."""


def use_lesson_style() -> None:
    """Apply [`LESSON_RC`][auvlab.teaching.style.LESSON_RC] to matplotlib."""
    mpl.rcParams.update(LESSON_RC)


def output_dir() -> Path:
    """Where lessons save their figures: ``$AUVLAB_LESSON_OUTPUT`` or a temp folder."""
    default = Path(tempfile.gettempdir()) / "auvlab_lessons"
    out = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", default))
    out.mkdir(parents=True, exist_ok=True)
    return out


def save(fig: Any, name: str) -> None:
    """Save ``fig`` as ``<output_dir>/<name>.png``.

    Returns nothing on purpose: as the last line of a notebook cell it prints nothing,
    and the figure itself is what the cell shows.
    """
    fig.savefig(output_dir() / f"{name}.png")
