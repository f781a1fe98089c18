"""Sliders where a notebook front end exists, the default figure everywhere else.

``explore(draw, Slider(...), ...)`` always draws the figure once with every control at its
default value, so the figure is there in a script, in an executed notebook and on the docs
page. In a live Jupyter front end (ipywidgets installed, an IPython kernel, and
``AUVLAB_HEADLESS`` not set) it also shows the sliders, and moving one redraws the figure
in place.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import matplotlib.pyplot as plt
from matplotlib.figure import Figure


@dataclass(frozen=True)
class Slider:
    """A numeric control: keyword ``name`` of the draw function, from ``low`` to ``high``."""

    name: str
    value: float
    low: float
    high: float
    step: float
    label: str = ""

    def __post_init__(self) -> None:
        if not self.low <= self.value <= self.high or self.step <= 0:
            raise ValueError(f"slider {self.name}: need low <= value <= high and step > 0")


@dataclass(frozen=True)
class Choice:
    """A control with a few named options; ``value`` is the default option."""

    name: str
    value: Any
    options: tuple[Any, ...]
    label: str = ""


Control = Slider | Choice


def live_front_end() -> bool:
    """True in a Jupyter front end that can show widgets (not headless, not a script)."""
    if os.environ.get("AUVLAB_HEADLESS", "") not in ("", "0"):
        return False
    try:
        import ipywidgets  # noqa: F401
        from IPython.core.getipython import get_ipython as _get_ipython
    except ImportError:
        return False
    # IPython's get_ipython() has no annotations: the running shell, or None.
    get_ipython: Callable[[], object | None] = _get_ipython
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


def defaults(*controls: Control) -> dict[str, Any]:
    """Keyword arguments with every control at its default value."""
    return {c.name: c.value for c in controls}


def explore(draw: Callable[..., Figure], *controls: Control) -> Figure:
    """Draw ``draw(**defaults)``; in a live notebook add sliders that redraw it.

    Returns the figure drawn with the default values (save it, or let the notebook show
    it). In a live front end the figures are shown in a widget output area instead, so
    they are not shown twice.
    """
    fig = draw(**defaults(*controls))
    if not live_front_end():
        return fig
    import ipywidgets as widgets
    from IPython.display import display as _display

    # IPython's display() has no annotations; this is the one signature used here.
    display: Callable[[object], None] = _display

    def widget(c: Control) -> Any:
        desc = c.label or c.name
        style = {"description_width": "initial"}
        if isinstance(c, Slider):
            return widgets.FloatSlider(value=c.value, min=c.low, max=c.high, step=c.step,
                                       description=desc, continuous_update=False,
                                       style=style)
        return widgets.Dropdown(options=list(c.options), value=c.value, description=desc,
                                style=style)

    boxes = {c.name: widget(c) for c in controls}
    out = widgets.Output()

    def redraw(**values: Any) -> None:
        with out:
            out.clear_output(wait=True)
            new = draw(**values)
            display(new)
            plt.close(new)

    plt.close(fig)  # interactive_output draws it again, inside the output area
    widgets.interactive_output(redraw, boxes)
    display(widgets.VBox([*boxes.values(), out]))
    return fig
