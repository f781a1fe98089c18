"""Closed-loop FMU speed beside the Python reference run of the same scenario.

    python benchmarks/bench_fmu.py [--repeats 5] [--case still_mpc --case wave_mpc ...]

For each case, median wall time of

* ``python``: :func:`auvlab.model.loop.simulate` (the reference);
* ``fmpy``: ``fmpy.simulate_fmu`` of the built FMU with every Trajectory signal recorded
  at T = 0.1 s (what ``auvlab fmu cosim`` runs; includes fmpy's own per-step Python loop,
  model-description parsing and validation);
* ``fmpy, no validation``: the same with the FMU extracted once, ``validate=False`` and
  the model description read once;
* ``C core``: one instance, initialised and advanced over the whole run in a single
  communication step (the FMU's own cost: instantiate + initialise + integrate).

Speed-ups are Python / FMU. The co-simulation's goal is >= 20x. One
invocation, one machine (shared and noisy: compare ratios, not absolutes).
"""

from __future__ import annotations

import argparse
import contextlib
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from auvlab.fmu import build_fmu
from auvlab.fmu.closed_loop import closed_loop_spec
from auvlab.fmu.cosim import start_values
from auvlab.model.loop import simulate
from auvlab.results.trajectory import SIGNALS
from auvlab.studies.experiments import paper_scenario

# the test fixture LoggedSlave (tests/fixtures/fmu_slave.py) steps the FMU by hand
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from fixtures.fmu_slave import LoggedSlave  # noqa: E402


def _median(f: Callable[[], object], repeats: int) -> float:
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main() -> None:
    import fmpy
    from fmpy import extract, read_model_description

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--case", action="append", dest="cases")
    args = ap.parse_args()
    cases = args.cases or ["still_mpc", "still_los1", "wave_mpc", "wave_los1"]
    print(f"# closed-loop FMU benchmark ({platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}, fmpy {fmpy.__version__})\n")
    names = [n for n in SIGNALS if n != "t"]
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_fmu(closed_loop_spec(), tmp)
        unzipped = extract(str(fmu), f"{tmp}/x")
        md = read_model_description(unzipped)
        print("| case | simulated (s) | python (s) | fmpy (s) | speed-up | "
              "fmpy, no validation (s) | speed-up | C core (s) | speed-up |")
        print("|---|---|---|---|---|---|---|---|---|")
        for case in cases:
            sc = paper_scenario(case)
            sv = start_values(sc, 16, 64)
            stop = float(int(sc.run.duration / sc.run.guidance_period + 1e-9)
                         * sc.run.guidance_period)
            ref = simulate(sc)
            t_py = _median(lambda sc=sc: simulate(sc), max(1, args.repeats // 2))
            T = sc.run.guidance_period
            t_fmpy = _median(lambda sv=sv, stop=stop, T=T: fmpy.simulate_fmu(
                str(fmu), output_interval=T, stop_time=stop, output=names,
                start_values=sv), args.repeats)
            t_fast = _median(lambda sv=sv, stop=stop, T=T: fmpy.simulate_fmu(
                unzipped, validate=False, model_description=md, output_interval=T,
                stop_time=stop, output=names, start_values=sv), args.repeats)

            def core(sv: dict[str, object] = sv, stop: float = stop) -> None:
                s = LoggedSlave(unzipped)
                s.initialize(sv)
                with contextlib.suppress(Exception):  # fmi2Discard at the path end
                    s.step(stop)
                s.fmu.freeInstance()

            t_core = _median(core, args.repeats)
            print(f"| {case} | {ref.t[-1]:.1f} | {t_py:.2f} | {t_fmpy:.3f} | "
                  f"{t_py / t_fmpy:.0f}x | {t_fast:.3f} | {t_py / t_fast:.0f}x | "
                  f"{t_core:.4f} | {t_py / t_core:.0f}x |")


if __name__ == "__main__":
    main()
