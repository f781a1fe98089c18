"""``auvlab plan``: files written, options, config errors, the --compare report."""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvlab.cli import main
from auvlab.settings.planner import PlannerSettings


@pytest.fixture()
def fast_config(tmp_path):
    cfg = tmp_path / "fast.toml"
    cfg.write_text("generations = 12\nn_particles = 8\n")
    return cfg


def test_plan_writes_json_and_figure(tmp_path, fast_config, capsys):
    out = tmp_path / "out"
    code = main(["plan", "--method", "pso", "--seed", "4", "--runs", "2", "--out", str(out),
                 "--config", str(fast_config)])
    assert code == 0
    captured = capsys.readouterr()
    printed = captured.out  # results: one line per run, the statistics, the paths
    assert "run 1/2 seed 4" in printed and "run 2/2 seed 5" in printed
    assert f"wrote {out / 'plan.json'} and {out / 'plan.png'}" in printed
    assert "auvlab plan: PSO, init lateral, 2 run(s), N_PSO = 8, G_g = 12" in captured.err
    assert "run 1/2" not in captured.err
    data = json.loads((out / "plan.json").read_text())
    assert data["method"] == "pso"
    w = np.array(data["waypoints"])
    assert w.shape == (6, 3)
    np.testing.assert_allclose(w[0], [0, -10, 5])
    np.testing.assert_allclose(w[-1], [100, -100, 5])
    for key in ("fitness", "L", "N1", "N2", "max_curvature", "history", "settings",
                "statistics", "runs", "dense"):
        assert key in data
    assert len(data["history"]) == 12
    assert data["settings"]["n_particles"] == 8 and data["settings"]["generations"] == 12
    assert [r["seed"] for r in data["runs"]] == [4, 5]
    fits = [r["fitness"] for r in data["runs"]]
    assert data["statistics"]["mean"] == pytest.approx(np.mean(fits))
    assert data["fitness"] == pytest.approx(data["L"] * (1 + data["N1"] + data["N2"]))
    png = (out / "plan.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_unknown_config_key_is_an_error_naming_it(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("generations = 12\nparticles = 8\n")
    code = main(["plan", "--config", str(cfg), "--out", str(tmp_path / "x")])
    assert code == 2
    assert "particles" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()  # stopped before any work


def test_bad_values_stop_before_work(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("c_max = 0.0\n")
    assert main(["plan", "--config", str(cfg), "--out", str(tmp_path / "y")]) == 2
    assert "c_max" in capsys.readouterr().err
    assert main(["plan", "--runs", "0", "--out", str(tmp_path / "y")]) == 2
    assert "--runs" in capsys.readouterr().err
    assert not (tmp_path / "y").exists()


def test_compare_report(tmp_path, fast_config, capsys):
    out = tmp_path / "cmp"
    code = main(["plan", "--compare", "--runs", "2", "--out", str(out),
                 "--config", str(fast_config)])
    assert code == 0
    md = (out / "compare.md").read_text()
    assert "151.2" in md and "141.4" in md
    rows = [line for line in md.splitlines() if line.startswith("| PSO") or
            line.startswith("| IPSO")]
    assert len(rows) == 6  # 2 methods x 3 initialisations
    data = json.loads((out / "compare.json").read_text())
    assert {(r["method"], r["init"]) for r in data["rows"]} == {
        (m, i) for m in ("pso", "ipso") for i in ("line", "jitter", "lateral")}
    for r in data["rows"]:
        assert r["statistics"]["mean"] == pytest.approx(np.mean(r["fitness"]))
    captured = capsys.readouterr()
    assert "| PSO" in captured.out and "| PSO" not in captured.err  # the table is the result
    # one progress line per run on stderr: 2 methods x 3 initialisations x 2 seeds
    assert sum(" run " in line for line in captured.err.splitlines()) == 12


def test_default_settings_match_the_cli_defaults():
    from auvlab.cli.plan import load_settings
    assert load_settings(None) == PlannerSettings()
    assert load_settings(None, "pso", "line") == PlannerSettings(method="pso", init="line")


def test_plan_without_figures_writes_only_the_json(tmp_path, fast_config, capsys):
    out = tmp_path / "nofig"
    assert main(["plan", "--seed", "1", "--runs", "1", "--out", str(out), "--config",
                 str(fast_config), "--no-figures"]) == 0
    assert (out / "plan.json").exists() and not (out / "plan.png").exists()
    with_fig = tmp_path / "fig"
    assert main(["plan", "--seed", "1", "--runs", "1", "--out", str(with_fig), "--config",
                 str(fast_config)]) == 0
    # the same plan either way
    assert json.loads((out / "plan.json").read_text())["fitness"] == \
        json.loads((with_fig / "plan.json").read_text())["fitness"]
