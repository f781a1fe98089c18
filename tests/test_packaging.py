"""The wheel's package list (pyproject.toml, written by hand because the FMU's C sources
are mapped from the top-level fmu/ folder) against the folders under auvlab/."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def configured() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"][
        "setuptools"]


def test_every_folder_under_auvlab_is_a_listed_package() -> None:
    on_disk = {".".join(p.parent.relative_to(ROOT).parts)
               for p in (ROOT / "auvlab").rglob("*") if p.is_file()
               and "__pycache__" not in p.parts}
    listed = set(configured()["packages"])
    assert on_disk - listed == set()
    assert listed - on_disk == {"auvlab.fmu.sources"}


def test_fmu_sources_map_to_the_top_level_fmu_folder() -> None:
    from auvlab.fmu.build import sources_dir

    assert configured()["package-dir"] == {"auvlab.fmu.sources": "fmu"}
    assert sources_dir() == ROOT / "fmu"
    assert {"closed_loop.c", "fmu_core.c", "fmi2_cs.c", "fmi3_cs.c", "boxqp.c"} <= {
        p.name for p in sources_dir().glob("*.c")}
