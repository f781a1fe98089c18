"""The committed parameter table is what its generator writes from auvlab.params today."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_parameters_page_matches_the_dataclasses(tmp_path):
    (tmp_path / "docs").mkdir()
    subprocess.run([sys.executable, str(REPO / "docs" / "scripts" / "gen_parameters.py")],
                   cwd=tmp_path, check=True, timeout=60)
    generated = (tmp_path / "docs" / "parameters.md").read_text(encoding="utf-8")
    committed = (REPO / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert generated == committed, "run: python docs/scripts/gen_parameters.py"
