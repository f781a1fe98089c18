"""``auvlab follow``: one closed-loop run from options or a TOML file."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from auvlab.cli.common import add_engine_option, add_figures_option, choose_engine
from auvlab.studies.experiments import PAPER_CASES


def add_parser(sub: argparse._SubParsersAction,
               parents: list[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "follow", parents=parents,
        help="run one path-following case",
        description="Run one closed-loop case: a paper case (--case) or the default "
        "scenario, with a TOML file (--config) and options on top. Writes the trajectory "
        "CSV, its metrics (JSON), the scenario (TOML) and a Fig. 3-style figure.")
    p.add_argument("--config", type=Path, help="TOML of scenario overrides")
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
    p.add_argument("--out", type=Path, default=Path("results/follow"),
                   help="output folder (default results/follow)")
    add_engine_option(p)
    add_figures_option(p)
    p.set_defaults(func=run)


def scenario_from_args(args: argparse.Namespace):  # -> Scenario
    """The Scenario the options describe (TOML first, then the case, then options)."""
    from auvlab.settings.scenario import Scenario, load_scenario
    from auvlab.studies.experiments import paper_scenario

    sc = load_scenario(args.config) if args.config else Scenario(name="follow")
    if args.case:
        sc = paper_scenario(args.case, sc.path.waypoints, sc)
    changes: dict[str, dict] = {"guidance": {}, "waves": {}, "plant": {}, "run": {}}
    g = changes["guidance"]
    if args.law:
        g["law"] = args.law
    if args.lookahead is not None:
        g["los"] = {"lookahead": args.lookahead}
    mpc = {}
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
    return sc.with_changes(**{k: v for k, v in changes.items() if v})


def run(args: argparse.Namespace) -> int:
    from auvlab.engine import simulate
    from auvlab.model.path import NaturalCubicSpline
    from auvlab.results.io import save_figure, write_json, write_text
    from auvlab.results.metrics import case_metrics
    from auvlab.settings.scenario import scenario_to_toml
    from auvlab.studies.reproduce import CONVERGENCE_BAND, WAVE_CONVERGENCE_BAND, WINDOW_START

    sc = scenario_from_args(args)  # every value validated before the run starts
    engine = choose_engine(args)
    path = NaturalCubicSpline(sc.path.waypoints)
    last = [-10.0]

    def progress(t: float, duration: float) -> None:
        if t - last[0] >= 10.0:
            last[0] = t
            print(f"  t = {t:5.0f} s / {duration:.0f} s", file=sys.stderr, flush=True)

    print(f"auvlab follow: {sc.name}, {sc.guidance.law} guidance, waves {sc.waves.kind}, "
          f"{engine} engine", file=sys.stderr)
    traj = simulate(sc, path, progress=progress, engine=engine)
    window = (min(WINDOW_START, float(traj.t[-1]) / 2), float(traj.t[-1]))
    band = WAVE_CONVERGENCE_BAND if sc.waves.kind != "none" else CONVERGENCE_BAND
    metrics = case_metrics(traj, window, band=band,
                           Delta_L=sc.guidance.mpc.Delta_L or 0.5)
    out = args.out
    traj.to_csv(out / "trajectory.csv")
    write_json(out / "metrics.json", {"scenario": sc.name, "window": window, "band": band,
                                      "metrics": metrics, "meta": traj.meta})
    write_text(out / "scenario.toml", scenario_to_toml(sc))
    written = ["trajectory.csv", "metrics.json", "scenario.toml"]
    if not args.no_figures:
        from auvlab.viz.follow import case_figure

        save_figure(case_figure({sc.name: traj}, path, sc.name), out / "follow.png", dpi=80)
        written.append("follow.png")
    print(f"stopped: {traj.meta['stop_reason']} at t = {traj.meta['final_time']:.1f} s; "
          f"QP failures: {traj.meta['qp_failures']}")
    for key in ("convergence_time_y_e", "convergence_time_z_e", "rms_window_y_e",
                "rms_window_z_e", "ms_delta_s", "ms_delta_r", "propulsive_energy"):
        print(f"  {key:24s} {metrics[key]:.6g}")
    print(f"wrote {out}/" + ", ".join(written), file=sys.stderr)
    return 0
