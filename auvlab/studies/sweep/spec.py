"""What a sweep is: parameter axes, guidance variants, run and metric settings.

A [`SweepSpec`][auvlab.studies.sweep.spec.SweepSpec] is built from a mapping (a TOML file,
[`load_sweep()`][auvlab.studies.sweep.spec.load_sweep]) or with
[`default_spec()`][auvlab.studies.sweep.spec.default_spec]; everything is validated when it
is built, so a bad range fails with a [`ParameterError`][auvlab.errors.ParameterError]
naming the key before any simulation starts.

Each parameter of a scenario section (``waves``, ``plant``, ``gains``, ``run``,
``initial``, ``vehicle``) is given as

* a scalar -- fixed for every case (``duration = 30.0``);
* a list -- a set of values (grid: each one; random: one drawn uniformly per sample);
* a table ``{min = a, max = b}`` -- a range (random: uniform, integers inclusive; grid:
  needs ``num``, the number of evenly spaced points, ``num = 1`` meaning ``min``).

Guidance laws are *variants*, not axes: every sampled environment is run with each
variant (``[[guidance]]`` tables), so MPC and LOS are compared on the same sea.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from auvlab.errors import ParameterError, check_choice, check_int
from auvlab.settings.budgets import MAX_SWEEP_CASES, check_sweep_size
from auvlab.settings.scenario import Scenario, load_scenario, read_toml
from auvlab.settings.schema import from_mapping, setting, validate
from auvlab.studies.experiments import LOS1_LOOKAHEAD, LOS2_LOOKAHEAD, WAVE_BOUNDARY_LAYER

#: Scenario sections whose scalar fields can be swept.
SECTIONS: tuple[str, ...] = ("waves", "plant", "gains", "run", "initial", "vehicle")
DESIGNS: tuple[str, ...] = ("random", "grid")
#: Largest wave seed drawn automatically for random samples.
MAX_WAVE_SEED = 2**31 - 1
_LABEL = re.compile(r"^[A-Za-z0-9_.+-]{1,40}$")


@dataclass(frozen=True)
class SweepHeader:
    """The ``[sweep]`` table: design, size, seed and base scenario of a sweep."""

    design: str = setting("random", choices=DESIGNS, doc="'random' samples or a 'grid'",
                          source="auvlab")
    samples: int = setting(8, low=1, high=MAX_SWEEP_CASES, doc="environments drawn "
                           "(random design)", source="auvlab")
    seed: int = setting(0, low=0, doc="seed of the random draws", source="auvlab")
    base: str | None = setting(None, kind="str", optional=True, max_length=4096,
                               doc="scenario TOML file the cases start from (relative to "
                               "the sweep file)", source="auvlab")

    def __post_init__(self) -> None:
        validate(self, "sweep")


@dataclass(frozen=True)
class Axis:
    """One scenario field of the sweep.

    ``kind`` is "fixed" (``values = (v,)``), "choice" (the listed values) or "range"
    (``values = (min, max)``, ``num`` points on a grid). ``integer`` marks int fields.
    """

    name: str  # dotted, e.g. "waves.height"
    kind: str
    values: tuple[Any, ...]
    num: int | None = None
    integer: bool = False

    @property
    def section(self) -> str:
        return self.name.split(".", 1)[0]

    @property
    def key(self) -> str:
        return self.name.split(".", 1)[1]

    def grid_values(self) -> tuple[Any, ...]:
        """The values this axis takes on a grid, in order."""
        if self.kind != "range":
            return self.values
        lo, hi = self.values
        n = int(self.num or 1)
        pts = [lo] if n == 1 else [lo + (hi - lo) * i / (n - 1) for i in range(n)]
        if self.integer:
            return tuple(dict.fromkeys(int(round(p)) for p in pts))
        return tuple(float(p) for p in pts)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "kind": self.kind, "values": list(self.values)}
        if self.num is not None:
            out["num"] = self.num
        return out


@dataclass(frozen=True)
class GuidanceVariant:
    """One guidance configuration every environment is run with."""

    label: str
    law: str  # "mpc" | "los"
    settings: tuple[tuple[str, Any], ...] = ()  # overrides of guidance.<law>

    def apply(self, scenario: Scenario) -> Scenario:
        return scenario.with_changes(guidance={"law": self.law, self.law: dict(self.settings)})

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.label, "law": self.law, **dict(self.settings)}


@dataclass(frozen=True)
class MetricSettings:
    """Arguments of [`auvlab.results.metrics.case_metrics()`][auvlab.results.metrics.case_metrics]
    used for every
    case."""

    window: tuple[float, float] | None = setting(
        (20.0, math.inf), kind="any", optional=True, unit="s",
        doc="[t_start, t_end] of the judged part of each run (t_end may be inf); none: the "
        "whole run", source="auvlab choice")
    band: float = setting(0.1, unit="m", low=0.0, low_open=True,
                          doc="error band of the settling metrics", source="auvlab choice")
    angle_band: float | None = setting(None, kind="float", optional=True, unit="rad", low=0.0,
                                       low_open=True, doc="angle band; none: band",
                                       source="auvlab choice")
    Delta_L: float = setting(WAVE_BOUNDARY_LAYER, unit="m", low=0.0, low_open=True,
                             doc="boundary-layer share (42)", source="paper Sec. 5.3")

    def __post_init__(self) -> None:
        validate(self, "metrics")
        if self.window is not None:
            w = self.window
            if isinstance(w, str | bytes | Mapping) or not isinstance(w, Sequence) \
                    or len(w) != 2 or not all(isinstance(x, int | float) and
                                              not isinstance(x, bool) for x in w):
                raise ParameterError("metrics.window", self.window,
                                     "a pair [t_start, t_end] of seconds (t_end may be inf)")
            t0, t1 = float(w[0]), float(w[1])
            if not 0.0 <= t0 <= 1e5:
                raise ParameterError("metrics.window[0]", t0, "a number in [0, 1e5] (s)")
            if not t1 > t0:
                raise ParameterError("metrics.window", self.window, "t_start < t_end")
            object.__setattr__(self, "window", (t0, t1))

    def to_dict(self) -> dict[str, Any]:
        return {"window": None if self.window is None else [repr(w) for w in self.window],
                "band": repr(self.band),
                "angle_band": None if self.angle_band is None else repr(self.angle_band),
                "Delta_L": repr(self.Delta_L)}


#: Start (s) of the default metric window [start, inf] of a sweep: the first 20 s (the
#: approach to the path) are not judged. A sweep whose definition leaves ``window`` out
#: starts its window at ``min(DEFAULT_WINDOW_START, shortest run.duration / 2)``, so a
#: short ``--duration`` still judges its second half.
DEFAULT_WINDOW_START = 20.0


def default_window(duration: float) -> tuple[float, float]:
    """The metric window of a sweep whose definition does not set one:
    ``[min(20 s, duration / 2), inf]`` for the shortest ``run.duration`` of the sweep."""
    return min(DEFAULT_WINDOW_START, duration / 2.0), math.inf


DEFAULT_VARIANTS: tuple[GuidanceVariant, ...] = (
    GuidanceVariant("mpc", "mpc", (("Delta_L", WAVE_BOUNDARY_LAYER),)),
    GuidanceVariant("los5", "los", (("lookahead", LOS1_LOOKAHEAD),)),
    GuidanceVariant("los15", "los", (("lookahead", LOS2_LOOKAHEAD),)),
)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep definition;
    [`auvlab.studies.sweep.cases.build_cases()`][auvlab.studies.sweep.cases.build_cases] expands
    it."""

    axes: tuple[Axis, ...]
    variants: tuple[GuidanceVariant, ...] = DEFAULT_VARIANTS
    design: str = "random"
    samples: int = 8
    seed: int = 0
    metrics: MetricSettings = field(default_factory=MetricSettings)
    base: Scenario = field(default_factory=Scenario)
    #: True when the definition left ``metrics.window`` out: the window then follows the
    #: shortest run.duration ([`default_window()`][auvlab.studies.sweep.spec.default_window]),
    #: also after [`with_overrides()`][auvlab.studies.sweep.spec.SweepSpec.with_overrides].
    window_follows_duration: bool = False

    def __post_init__(self) -> None:
        for name, kind, item in (("axes", tuple, Axis), ("variants", tuple, GuidanceVariant)):
            value = getattr(self, name)
            if not isinstance(value, kind) or not all(isinstance(v, item) for v in value):
                raise ParameterError(name, value, f"a tuple of {item.__name__}")
        if not isinstance(self.metrics, MetricSettings):
            raise ParameterError("metrics", self.metrics, "a MetricSettings")
        if not isinstance(self.base, Scenario):
            raise ParameterError("sweep.base", self.base, "a Scenario")
        check_choice("sweep.design", self.design, DESIGNS)
        object.__setattr__(self, "samples",
                           check_int("sweep.samples", self.samples, 1, MAX_SWEEP_CASES))
        object.__setattr__(self, "seed", check_int("sweep.seed", self.seed, 0))
        if not self.variants:
            raise ParameterError("guidance", [], "at least one [[guidance]] variant")
        labels = [v.label for v in self.variants]
        if len(set(labels)) != len(labels):
            raise ParameterError("guidance.label", labels, "distinct variant labels")
        names = [a.name for a in self.axes]
        if len(set(names)) != len(names):
            raise ParameterError("sweep axes", names, "each parameter given once")
        duration = self.fixed_scenario().run.duration
        for a in self.axes:
            if a.name == "run.duration":
                duration = min(a.values)
        if self.window_follows_duration:
            object.__setattr__(self, "metrics", dataclasses.replace(
                self.metrics, window=default_window(duration)))
        if self.metrics.window is not None and self.metrics.window[0] >= duration:
            t0 = self.metrics.window[0]
            raise ParameterError(
                "metrics.window", list(self.metrics.window),
                f"t_start < run.duration = {duration:g} s: set window = [t_start, inf] "
                f"under [metrics] in the --config file with t_start < {duration:g}, or give "
                f"a --duration (run.duration) above t_start = {t0:g} s")
        if self.design == "grid":  # sizes multiply: bound the product, before expanding
            sizes = [len(a.values) if a.kind != "range" else int(a.num or 1)
                     for a in self.axes]
            largest = max(range(len(sizes)), key=sizes.__getitem__) if sizes else None
            field = "sweep" if largest is None else f"{self.axes[largest].name}.num"
            shown = sizes[largest] if largest is not None else sizes
            check_sweep_size(field, shown, math.prod(sizes) * len(self.variants),
                             " x ".join(map(str, sizes)) + f" grid points x "
                             f"{len(self.variants)} guidance variants")
        else:
            check_sweep_size("sweep.samples", self.samples, self.samples * len(self.variants),
                             f"{self.samples} samples x {len(self.variants)} guidance variants")

    @property
    def varied(self) -> tuple[Axis, ...]:
        """Axes that are not fixed."""
        return tuple(a for a in self.axes if a.kind != "fixed")

    def fixed_scenario(self) -> Scenario:
        """The base scenario with every fixed axis applied."""
        return apply_values(self.base, {a.name: a.values[0] for a in self.axes
                                        if a.kind == "fixed"})

    def n_settings(self) -> int:
        """Number of environments (samples or grid points)."""
        if self.design == "random":
            return self.samples
        return math.prod(len(a.grid_values()) for a in self.axes)

    def with_overrides(self, *, samples: int | None = None, seed: int | None = None,
                       duration: float | None = None) -> SweepSpec:
        """A copy with the command-line overrides applied (and validated)."""
        axes = self.axes
        if duration is not None:
            axes = tuple(a for a in axes if a.name != "run.duration")
            axes += (_make_axis(self.base, "run", "duration", duration),)
        if samples is not None and self.design != "random":
            raise ParameterError("sweep.samples", samples, "no value: a grid sweep's size "
                                 "follows from its axes (use design = \"random\")")
        return dataclasses.replace(
            self, axes=axes, samples=self.samples if samples is None else samples,
            seed=self.seed if seed is None else seed)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready record of the definition (written next to the table)."""
        return {"design": self.design, "samples": self.samples, "seed": self.seed,
                "axes": [a.to_dict() for a in self.axes],
                "guidance": [v.to_dict() for v in self.variants],
                "metrics": self.metrics.to_dict(), "base": self.base.name}


# --------------------------------------------------------------------------------------
# building
# --------------------------------------------------------------------------------------
def apply_values(scenario: Scenario, values: Mapping[str, Any]) -> Scenario:
    """``scenario`` with dotted ``section.field`` values applied."""
    changes: dict[str, dict[str, Any]] = {}
    for name, value in values.items():
        section, key = name.split(".", 1)
        changes.setdefault(section, {})[key] = value
    return scenario.with_changes(**changes) if changes else scenario


def _field_kind(base: Scenario, section: str, key: str, value: Any) -> type:
    if section not in SECTIONS:
        raise ParameterError(section, value, "a sweepable section: " + ", ".join(SECTIONS))
    obj = getattr(base, section)
    known = {f.name for f in fields(obj)}
    if key not in known:
        raise ParameterError(f"{section}.{key}", value,
                             "a known key: " + ", ".join(sorted(known)))
    current = getattr(obj, key)
    if current is None:
        return float
    if isinstance(current, bool | int | float | str):
        return type(current)
    raise ParameterError(f"{section}.{key}", current, "a scalar field (this one cannot be swept)")


def _check_value(base: Scenario, name: str, value: Any, where: str) -> Any:
    """Apply ``value`` alone to the base scenario so its own validation runs; an error
    names ``where`` (e.g. ``waves.height.max``) and keeps the field's allowed range."""
    try:
        applied = apply_values(base, {name: value})
    except ParameterError as exc:
        raise ParameterError(where, exc.value, exc.allowed) from None
    section, key = name.split(".", 1)
    return getattr(getattr(applied, section), key)


def _make_axis(base: Scenario, section: str, key: str, spec: Any) -> Axis:
    name = f"{section}.{key}"
    kind = _field_kind(base, section, key, spec)
    integer = kind is int
    if isinstance(spec, Mapping):
        unknown = set(spec) - {"min", "max", "num"}
        if unknown:
            raise ParameterError(f"{name}.{sorted(unknown)[0]}", spec[sorted(unknown)[0]],
                                 "a range key: min, max, num")
        if kind not in (int, float):
            raise ParameterError(name, dict(spec), "a value or a list of values (not a range)")
        for k in ("min", "max"):
            if k not in spec:
                raise ParameterError(f"{name}.{k}", None, "a number (a range needs min and max)")
        lo = _check_value(base, name, spec["min"], f"{name}.min")
        hi = _check_value(base, name, spec["max"], f"{name}.max")
        if integer and not (isinstance(spec["min"], int) and isinstance(spec["max"], int)):
            raise ParameterError(name, dict(spec), "integer min and max")
        if hi < lo:
            raise ParameterError(f"{name}.max", spec["max"], f"a number >= min = {lo!r}")
        num = spec.get("num")
        if num is not None:
            check_int(f"{name}.num", num, 1, 10_000)
        return Axis(name, "range", (lo, hi), num, integer)
    if isinstance(spec, list):
        if not spec:
            raise ParameterError(name, spec, "a non-empty list of values")
        values = tuple(_check_value(base, name, v, f"{name}[{i}]") for i, v in enumerate(spec))
        return Axis(name, "choice", values, None, integer)
    return Axis(name, "fixed", (_check_value(base, name, spec, name),), None, integer)


def _make_variant(base: Scenario, data: Any, index: int) -> GuidanceVariant:
    where = f"guidance[{index}]"
    if not isinstance(data, Mapping):
        raise ParameterError(where, data, "a table with law = \"mpc\" or \"los\"")
    raw_law: Any = data.get("law")
    law = check_choice(f"{where}.law", raw_law, ("mpc", "los"))
    settings = tuple((k, v) for k, v in data.items() if k not in ("law", "label"))
    try:  # validate the settings first, so a bad value is named before it is used
        GuidanceVariant("check", law, settings).apply(base)
    except ParameterError as exc:  # name the variant, keep the allowed range
        field = exc.field.removeprefix("guidance.")
        raise ParameterError(f"{where}.{field}", exc.value, exc.allowed) from None
    default_label = law if law == "mpc" else "los"
    if law == "los" and "lookahead" in data:
        default_label = f"los{float(data['lookahead']):g}"
    label = data.get("label", default_label)
    if not isinstance(label, str) or not _LABEL.match(label):
        raise ParameterError(f"{where}.label", label, "1-40 letters, digits or _ . + -")
    return GuidanceVariant(label, law, settings)


def _default_axes(design: str) -> dict[str, dict[str, Any]]:
    """Sections added when the file does not mention them (random seas by default)."""
    axes: dict[str, dict[str, Any]] = {"waves": {"kind": "irregular"}}
    if design == "random":
        axes["waves"]["seed"] = {"min": 0, "max": MAX_WAVE_SEED}
    return axes


def spec_from_mapping(data: Mapping[str, Any], *, root: Path | None = None) -> SweepSpec:
    """Build and validate a sweep from nested mappings (the TOML layout of docs/sweep.md).

    ``root`` resolves a relative ``sweep.base`` scenario file.
    """
    if not isinstance(data, Mapping):
        raise ParameterError("the document", data, "tables of a sweep definition")
    known_top = {"sweep", "metrics", "guidance", *SECTIONS}
    for key in data:
        if key not in known_top:
            raise ParameterError(key, data[key], "a known table: " + ", ".join(sorted(known_top)))
    head_data = data.get("sweep", {})
    head = from_mapping(SweepHeader(), head_data, "sweep")
    design = head.design
    base = Scenario(name="sweep")
    if head.base is not None:
        path = Path(head.base)
        if root is not None and not path.is_absolute():
            path = root / path
        if not path.is_file():
            raise ParameterError("sweep.base", str(path), "an existing scenario TOML file")
        base = load_scenario(path)

    for section in SECTIONS:
        if not isinstance(data.get(section, {}), Mapping):
            raise ParameterError(section, data[section], f"a table [{section}] of parameters")
    sections: dict[str, dict[str, Any]] = {}
    for section, defaults in _default_axes(design).items():
        given = data.get(section, {})
        sections[section] = {k: v for k, v in defaults.items() if k not in given}
    for section in SECTIONS:
        sections.setdefault(section, {}).update(data.get(section, {}))
    axes = tuple(_make_axis(base, s, k, v) for s in SECTIONS for k, v in sections[s].items())

    metrics_data = data.get("metrics", {})
    metrics = from_mapping(MetricSettings(), metrics_data, "metrics")
    follows = isinstance(metrics_data, Mapping) and "window" not in metrics_data

    variants_data = data.get("guidance")
    if variants_data is None:
        variants = DEFAULT_VARIANTS
    elif isinstance(variants_data, Sequence) and not isinstance(variants_data, str):
        variants = tuple(_make_variant(base, v, i) for i, v in enumerate(variants_data))
    else:
        raise ParameterError("guidance", variants_data, "an array of [[guidance]] tables")

    kwargs: dict[str, Any] = {"samples": head.samples, "seed": head.seed}
    if design == "grid" and "samples" in head_data:
        raise ParameterError("sweep.samples", head.samples,
                             "no value: a grid sweep's size follows from its axes")
    if design == "grid":
        for a in axes:
            if a.kind == "range" and a.num is None:
                raise ParameterError(f"{a.name}.num", None,
                                     "an integer >= 1 (a grid range needs num points)")
    else:
        for a in axes:
            if a.num is not None:
                raise ParameterError(f"{a.name}.num", a.num,
                                     "no value: num is for design = \"grid\"")
    return SweepSpec(axes=axes, variants=variants, design=design, metrics=metrics, base=base,
                     window_follows_duration=follows, **kwargs)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read a sweep definition from TOML (see docs/sweep.md)."""
    path = Path(path)
    return spec_from_mapping(read_toml(path, "--config"), root=path.parent)


def default_spec(samples: int = 8, seed: int = 0, duration: float | None = None) -> SweepSpec:
    """The sweep ``auvlab sweep`` runs without ``--config``: irregular seas with height
    0.5-1.5 m, peak period 4-8 s, any direction, a new realisation per sample, and a
    +-20 % model uncertainty, each run with MPC, LOS-1 and LOS-2."""
    data: dict[str, Any] = {
        "sweep": {"design": "random", "samples": samples, "seed": seed},
        "waves": {"height": {"min": 0.5, "max": 1.5}, "period": {"min": 4.0, "max": 8.0},
                  "direction": {"min": 0.0, "max": 2.0 * math.pi}},
        "plant": {"hydro_scale": {"min": 0.8, "max": 1.2}},
    }
    if duration is not None:
        data["run"] = {"duration": duration}
    return spec_from_mapping(data)
