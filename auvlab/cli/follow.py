"""``auvlab follow``: one closed-loop run from options or a TOML file.

Results (the stop reason, the metrics, the files written) go to stdout; the run's
progress and notes to stderr. A run that diverges still writes its files and exits with
``EXIT_DIVERGED`` (3) and a one-line message naming the likely setting.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from auvlab.cli.common import (
    EXIT_DIVERGED,
    EXIT_OK,
    add_engine_option,
    add_figures_option,
    check_input_file,
    choose_engine,
    discard_stale_figures,
    naming_options,
    path_option,
    prepare_output_dir,
    reading_settings,
    writing_results,
)
from auvlab.studies.experiments import PAPER_CASES

if TYPE_CHECKING:
    from auvlab.results.trajectory import Trajectory
    from auvlab.settings.scenario import Scenario

log = logging.getLogger("auvlab.cli.follow")

#: The scenario field each option sets (errors about the field name the option).
OPTION_FIELDS = {
    "guidance.law": "--law",
    "guidance.los.lookahead": "--lookahead",
    "guidance.mpc.Delta_L": "--boundary-layer",
    "guidance.mpc.backend": "--backend",
    "waves.kind": "--waves",
    "waves.height": "--wave-height",
    "waves.period": "--wave-period",
    "waves.direction": "--wave-direction",
    "waves.seed": "--wave-seed",
    "plant.model": "--plant",
    "plant.hydro_scale": "--hydro-scale",
    "run.duration": "--duration",
}

#: Options whose unit is not their field's.
OPTION_NOTES = {"--wave-direction": "the option is in degrees, the field in rad"}

FILES = ("trajectory.csv", "metrics.json", "scenario.toml", "follow.png")

#: Metrics printed as the run's result lines (all of them are in metrics.json).
SHOWN_METRICS = ("convergence_time_y_e", "convergence_time_z_e", "rms_window_y_e",
                 "rms_window_z_e", "ms_delta_s", "ms_delta_r", "propulsive_energy")


def add_parser(sub: argparse._SubParsersAction,  # type: ignore[type-arg]
               parents: list[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "follow", parents=parents,
        help="run one path-following case",
        description="Run one closed-loop case: a paper case (--case) or the default "
        "scenario, with a TOML file (--config) and options on top. Writes the trajectory "
        "CSV, its metrics (JSON), the scenario (TOML) and a Fig. 3-style figure. Exit "
        "code 3 when the run diverged (its files are still written).")
    p.add_argument("--config", type=path_option, help="TOML of scenario overrides")
    p.add_argument("--case", choices=PAPER_CASES, help="start from one of the paper's cases")
    p.add_argument("--law", choices=("mpc", "los"), help="guidance law")
    p.add_argument("--lookahead", type=float, help="LOS lookahead Delta (m)")
    p.add_argument("--boundary-layer", type=float, help="MPC boundary layer Delta_L (m)")
    p.add_argument("--backend", choices=("daqp", "cvxpy"), help="MPC QP back end")
    p.add_argument("--waves", choices=("none", "regular", "irregular"), help="wave model")
    p.add_argument("--wave-height", type=float, help="wave (significant) height (m)")
    p.add_argument("--wave-period", type=float, help="wave (peak) period (s)")
    p.add_argument("--wave-direction", type=float, help="wave direction (deg, travelling to)")
    p.add_argument("--wave-seed", type=int, help="seed of the irregular sea")
    p.add_argument("--plant", choices=("coupled", "nominal"), help="simulated vehicle model")
    p.add_argument("--hydro-scale", type=float, help="plant hydrodynamic coefficient scale")
    p.add_argument("--duration", type=float, help="run length cap (s)")
    p.add_argument("--out", type=path_option, default=Path("results/follow"),
                   help="output folder (default results/follow)")
    add_engine_option(p)
    add_figures_option(p)
    p.set_defaults(func=run)


def _option_values(args: argparse.Namespace) -> dict[str, object]:
    return {opt: getattr(args, opt[2:].replace("-", "_")) for opt in OPTION_FIELDS.values()}


def _option_changes(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """The scenario sections the command-line options change."""
    changes: dict[str, dict[str, Any]] = {"guidance": {}, "waves": {}, "plant": {}, "run": {}}
    g = changes["guidance"]
    if args.law:
        g["law"] = args.law
    if args.lookahead is not None:
        g["los"] = {"lookahead": args.lookahead}
    mpc: dict[str, Any] = {}
    if args.boundary_layer is not None:
        mpc["Delta_L"] = args.boundary_layer
    if args.backend:
        mpc["backend"] = args.backend
    if mpc:
        g["mpc"] = mpc
    w = changes["waves"]
    for opt, key in (("waves", "kind"), ("wave_height", "height"), ("wave_period", "period"),
                     ("wave_seed", "seed")):
        if getattr(args, opt) is not None:
            w[key] = getattr(args, opt)
    if args.wave_direction is not None:
        w["direction"] = math.radians(args.wave_direction)
    if args.plant:
        changes["plant"]["model"] = args.plant
    if args.hydro_scale is not None:
        changes["plant"]["hydro_scale"] = args.hydro_scale
    if args.duration is not None:
        changes["run"]["duration"] = args.duration
    return {k: v for k, v in changes.items() if v}


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The Scenario the options describe (TOML first, then the case, then options).

    Raises:
        CLIError: a bad ``--config`` file (naming it and the field) or an option out of
            range (naming the option and the field it sets).
    """
    from auvlab.settings.scenario import Scenario, load_scenario, scenario_to_toml
    from auvlab.studies.experiments import paper_scenario

    sc = Scenario(name="follow")
    if args.config is not None:
        config = check_input_file(args.config, "--config")
        with reading_settings(config, "--config"):
            sc = load_scenario(config)
            if args.case:
                sc = paper_scenario(args.case, sc.path.waypoints, sc)
            scenario_to_toml(sc)  # what is written after the run must be writable now
    elif args.case:
        sc = paper_scenario(args.case, sc.path.waypoints, sc)
    with naming_options(OPTION_FIELDS, _option_values(args), OPTION_NOTES):
        return sc.with_changes(**_option_changes(args))


def changed_settings(sc: Scenario) -> list[str]:
    """Dotted names of the fields of ``sc`` that differ from the defaults (not the name)."""
    from auvlab.settings.scenario import Scenario

    found: list[str] = []

    def walk(obj: Any, ref: Any, prefix: str) -> None:
        for f in dataclasses.fields(obj):
            a, b = getattr(obj, f.name), getattr(ref, f.name)
            if dataclasses.is_dataclass(a) and not isinstance(a, type):
                walk(a, b, f"{prefix}{f.name}.")
            elif a != b and not (isinstance(a, float) and isinstance(b, float)
                                 and math.isnan(a) and math.isnan(b)):
                found.append(f"{prefix}{f.name}")

    walk(sc, Scenario(name=sc.name), "")
    return found


def divergence_message(sc: Scenario, traj: Trajectory | None, cause: str) -> str:
    """One line: what diverged and the settings most likely behind it."""
    detail = str(traj.meta.get("divergence") or traj.meta.get("stop_reason")) \
        if traj is not None else cause
    changed = changed_settings(sc)
    if not changed:
        hint = "every setting is at its default"
    else:
        shown = ", ".join(changed[:8]) + (f" (+{len(changed) - 8} more)"
                                          if len(changed) > 8 else "")
        hint = f"settings changed from the defaults: {shown}"
    return f"the run diverged: {detail}; {hint}"


def run_metrics(sc: Scenario, traj: Trajectory
                ) -> tuple[tuple[float, float], float, dict[str, float] | None]:
    """The metric window, the convergence band and the metrics of ``traj``.

    The window is the reproduction's (from WINDOW_START, or the second half of a shorter
    run); a run too short for it (one that diverged early) is measured over all of it,
    and one with a single sample has no metrics (None).
    """
    from auvlab.errors import ParameterError
    from auvlab.results.metrics import case_metrics
    from auvlab.studies.reproduce import CONVERGENCE_BAND, WAVE_CONVERGENCE_BAND, WINDOW_START

    end = float(traj.t[-1])
    band = WAVE_CONVERGENCE_BAND if sc.waves.kind != "none" else CONVERGENCE_BAND
    windows = [(min(WINDOW_START, end / 2), end), (float(traj.t[0]), end)]
    for window in windows:
        try:
            return window, band, case_metrics(traj, window, band=band,
                                              Delta_L=sc.guidance.mpc.Delta_L or 0.5)
        except ParameterError as exc:
            log.debug("no metrics over %s: %s", window, exc)
    log.warning("no metrics: the run has %d sample(s)", len(traj.t))
    return windows[-1], band, None


def is_diverged(traj: Trajectory) -> bool:
    return str(traj.meta.get("stop_reason", "")).startswith("diverged")


def run(args: argparse.Namespace) -> int:
    from auvlab.engine import simulate
    from auvlab.model.path import NaturalCubicSpline
    from auvlab.results.io import save_figure, write_json, write_text
    from auvlab.results.metrics import metric_unit
    from auvlab.settings.scenario import scenario_to_toml

    sc = scenario_from_args(args)  # every value validated before the run starts
    out = prepare_output_dir(args.out, "--out", files=FILES)
    engine = choose_engine(args)
    path = NaturalCubicSpline(sc.path.waypoints)
    last = [-10.0]

    def progress(t: float, duration: float) -> None:
        if t - last[0] >= 10.0:
            last[0] = t
            log.info("  t = %5.0f s / %.0f s", t, duration)

    log.info("auvlab follow: %s, %s guidance, waves %s, %s engine", sc.name,
             sc.guidance.law, sc.waves.kind, engine)
    log.debug("settings changed from the defaults: %s", ", ".join(changed_settings(sc)))
    try:
        traj = simulate(sc, path, progress=progress, engine=engine)
    except ArithmeticError as exc:  # overflow or a vanishing divisor inside the loop
        log.debug("the run failed", exc_info=True)
        log.error("%s; nothing written", divergence_message(
            sc, None, f"{type(exc).__name__} ({exc})"))
        return EXIT_DIVERGED
    traj.meta["engine"] = engine  # the one that ran, after any fallback
    log.debug("run finished: %s", traj.meta)
    window, band, metrics = run_metrics(sc, traj)
    with writing_results(out):
        traj.to_csv(out / "trajectory.csv")
        units = None if metrics is None else {k: metric_unit(k) for k in metrics}
        write_json(out / "metrics.json", {"scenario": sc.name, "engine": engine,
                                          "window": window, "band": band, "metrics": metrics,
                                          "units": units, "meta": traj.meta})
        write_text(out / "scenario.toml", f"# run by auvlab follow on the {engine} engine "
                   f"(--engine {engine})\n" + scenario_to_toml(sc))
        written = ["trajectory.csv", "metrics.json", "scenario.toml"]
        if args.no_figures:
            discard_stale_figures(out, ["follow.png"], "--no-figures")
        elif len(traj.t) < 2:
            why = "no figure: the run stopped after its first sample"
            if not discard_stale_figures(out, ["follow.png"], why, level=logging.WARNING):
                log.warning("%s", why)
        else:
            from auvlab.viz.follow import case_figure

            save_figure(case_figure({sc.name: traj}, path, sc.name), out / "follow.png",
                        dpi=80)
            written.append("follow.png")
    print(f"stopped: {traj.meta['stop_reason']} at t = {traj.meta['final_time']:.1f} s; "
          f"QP failures: {traj.meta['qp_failures']}")
    for key in SHOWN_METRICS:
        print(f"  {key:24s} {metrics[key]:.6g}" if metrics else f"  {key:24s} n/a")
    print(f"wrote {out}/" + ", ".join(written))
    if is_diverged(traj):
        log.error("%s", divergence_message(sc, traj, ""))
        return EXIT_DIVERGED
    return EXIT_OK
