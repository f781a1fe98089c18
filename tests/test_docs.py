"""The committed parameter table is what its generator writes from auvlab.settings.scenario today;
the docs' maths is well formed, MathJax is pinned, and every lesson is listed."""

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_parameters_page_matches_the_dataclasses(tmp_path):
    (tmp_path / "docs").mkdir()
    subprocess.run([sys.executable, str(REPO / "docs" / "scripts" / "gen_parameters.py")],
                   cwd=tmp_path, check=True, timeout=60)
    generated = (tmp_path / "docs" / "parameters.md").read_text(encoding="utf-8")
    committed = (REPO / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert generated == committed, "run: python docs/scripts/gen_parameters.py"


# -- the docs site's maths and lesson list (no browser needed; see test_docs_browser.py) --


def _hook():
    spec = importlib.util.spec_from_file_location("auvlab_docs_hook",
                                                  REPO / "docs" / "hooks" / "mathjax.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_mathjax_is_pinned_exactly_and_locked():
    pinned = json.loads((REPO / "package.json").read_text(encoding="utf-8"))
    version = pinned["dependencies"]["mathjax"]
    assert re.fullmatch(r"\d+\.\d+\.\d+", version), f"pin an exact version, not {version!r}"
    lock = json.loads((REPO / "package-lock.json").read_text(encoding="utf-8"))
    assert lock["packages"]["node_modules/mathjax"]["version"] == version


def test_the_build_stops_with_the_install_command_when_mathjax_is_missing(tmp_path,
                                                                            monkeypatch):
    pytest.importorskip("mkdocs")
    from mkdocs.exceptions import PluginError

    hook = _hook()
    monkeypatch.setattr(hook, "MATHJAX", tmp_path / "node_modules" / "mathjax")
    with pytest.raises(PluginError, match="npm ci"):
        hook.check_mathjax()
    (tmp_path / "node_modules" / "mathjax" / "es5").mkdir(parents=True)
    (tmp_path / "node_modules" / "mathjax" / "es5" / "tex-chtml.js").write_text("//")
    (tmp_path / "node_modules" / "mathjax" / "package.json").write_text('{"version": "0.0.1"}')
    with pytest.raises(PluginError, match=r"0\.0\.1.*pins.*npm ci"):
        hook.check_mathjax()


def test_the_nbconvert_mathjax_loader_is_removed_from_lesson_pages():
    pytest.importorskip("mkdocs")
    hook = _hook()
    page = ('<p>a</p><!-- Load mathjax -->\n<script src=""> </script>\n<script type="text/'
            'x-mathjax-config">$ $</script>\n<!-- End of mathjax configuration --><p>b</p>')
    assert hook.on_post_page(page, None, None) == "<p>a</p><p>b</p>"
    assert hook.on_post_page("<p>$x$</p>", None, None) == "<p>$x$</p>"


def test_cdn_links_of_generated_pages_point_at_the_local_copy():
    pytest.importorskip("mkdocs")
    hook = _hook()

    class Page:
        url = "lessons/08_los_vs_mpc_waves/"

    cdn = '<link href="https://maxcdn.bootstrapcdn.com/font-awesome/4.4.0/css/font-awesome.min.css">'
    out = hook.on_post_page(cdn, Page(), None)
    assert out == '<link href="../../assets/font-awesome/css/font-awesome.min.css">'


DOCS_PAGES = sorted((REPO / "docs").glob("*.md"))


@pytest.mark.parametrize("page", DOCS_PAGES, ids=[p.stem for p in DOCS_PAGES])
def test_display_maths_is_well_formed(page):
    """$$ blocks open and close in pairs and are not glued to each other (a closing $$
    directly followed by an opening one renders as a stray $$$$)."""
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.DOTALL)
    text = re.sub(r"`[^`\n]*`", "", text)
    assert text.count("$$") % 2 == 0, f"{page.name}: unpaired $$"
    glued = re.search(r"\$\$[ \t]*\n[ \t]*\$\$", text)
    assert glued is None, f"{page.name}: two $$ blocks glued together at {glued.start()}"
    assert "\\(" not in text and "\\[" not in text, f"{page.name}: use $...$ and $$...$$"


def test_every_lesson_is_in_the_nav_and_the_lesson_lists():
    config = (REPO / "mkdocs.yml").read_text(encoding="utf-8")
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    index = (REPO / "docs" / "index.md").read_text(encoding="utf-8")
    for lesson in sorted((REPO / "lessons").glob("[0-9][0-9]_*.py")):
        rel = f"lessons/{lesson.name}"
        assert rel in config, f"{rel} missing from the nav of mkdocs.yml"
        assert rel in readme, f"{rel} missing from the README's lesson table"
        assert rel in index, f"{rel} missing from docs/index.md"
