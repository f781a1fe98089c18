"""The built docs site in a real browser: maths typeset, no raw TeX, lesson figures shown.

Headless Chromium (Debian package ``chromium``) loads the theory page, every stage page and
every lesson page from a local ``http.server``, lets MathJax run (``--virtual-time-budget``
and the ``data-mathjax`` marker docs/javascripts/mathjax-config.js sets on ``<html>``
when typesetting has finished) and hands back the DOM (``--dump-dom``), which is checked
with the standard library's HTML parser:

* MathJax finished without error, and no formula failed to parse (``mjx-merror``);
* every formula of the page is typeset: each ``arithmatex`` element of a Markdown page
  holds an ``mjx-container``, and a page whose source has maths has at least one;
* the visible text (script, style, code, pre and typeset maths removed) holds no raw
  delimiter: ``$$``, ``$``, ``\\(``, ``\\)``, ``\\[``, ``\\]``;
* a lesson page shows its outputs and at least one figure (``<img>`` with a PNG);
* the page needs no network: every script and stylesheet is local, no empty ``src``, no
  request for a file the site does not have;
* no formula of a Markdown page holds a stray ``$`` (two ``$$`` blocks glued together).

The site is built (``mkdocs build --strict``) when ``build/site`` is missing or older than
its sources. Without Chromium (or mkdocs, or the npm MathJax) the test skips, unless
``AUVLAB_REQUIRE_BROWSER=1``, which CI sets: then it fails.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
from html.parser import HTMLParser
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SITE = REPO / "build" / "site"
REQUIRED = os.environ.get("AUVLAB_REQUIRE_BROWSER") == "1"
BUILD_TIMEOUT = 900
PAGE_TIMEOUT = 120
VIRTUAL_TIME_MS = 30_000

# docs page (site path) -> its Markdown source
STAGE_PAGES = ["theory", "planning", "mpc", "waves", "metrics", "sweep", "fmu"]
LESSONS = sorted((REPO / "lessons").glob("[0-9][0-9]_*.py"))

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--hide-scrollbars",
                  "--mute-audio"]

RAW_DELIMITERS = ("$$", "$", "\\(", "\\)", "\\[", "\\]")
HIDDEN_TAGS = {"script", "style", "code", "pre", "textarea", "noscript", "svg", "mjx-container"}
# mkdocs-jupyter's copy-button text (display: none); the search box and its results
HIDDEN_CLASSES = {"clipboard-copy-txt", "md-search"}
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
        "track", "wbr", "param"}
MATHS_IN_SOURCE = re.compile(r"\$[^$\s][^$]*\$|\\\(|\\\[")


def _fail_or_skip(reason: str):
    if REQUIRED:
        pytest.fail(f"{reason} (AUVLAB_REQUIRE_BROWSER=1)")
    pytest.skip(reason)


# -- a minimal DOM --------------------------------------------------------------------


class Node:
    __slots__ = ("tag", "attrs", "children", "parent")

    def __init__(self, tag: str, attrs: dict[str, str], parent: Node | None):
        self.tag, self.attrs, self.children, self.parent = tag, attrs, [], parent

    @property
    def classes(self) -> set[str]:
        return set(self.attrs.get("class", "").split())

    def iter(self):
        yield self
        for child in self.children:
            if isinstance(child, Node):
                yield from child.iter()

    def find_all(self, tag: str | None = None, cls: str | None = None) -> list[Node]:
        return [n for n in self.iter() if (tag is None or n.tag == tag)
                and (cls is None or cls in n.classes)]

    def text(self, skip=lambda node: False) -> str:
        if skip(self):
            return " "
        return "".join(c if isinstance(c, str) else c.text(skip) for c in self.children)


class _Builder(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.root = Node("#document", {}, None)
        self.node = self.root

    def handle_starttag(self, tag, attrs):
        node = Node(tag, {k: v or "" for k, v in attrs}, self.node)
        self.node.children.append(node)
        if tag not in VOID:
            self.node = node

    def handle_startendtag(self, tag, attrs):
        self.node.children.append(Node(tag, {k: v or "" for k, v in attrs}, self.node))

    def handle_endtag(self, tag):
        node = self.node
        while node is not None and node.tag != tag:
            node = node.parent
        if node is not None and node.parent is not None:  # ignore stray end tags
            self.node = node.parent

    def handle_data(self, data):
        self.node.children.append(data)


def parse(html: str) -> Node:
    builder = _Builder()
    builder.feed(html)
    builder.close()
    return builder.root


def visible_text(root: Node) -> str:
    return root.text(lambda n: n.tag in HIDDEN_TAGS or bool(n.classes & HIDDEN_CLASSES))


# -- fixtures -------------------------------------------------------------------------


def _sources() -> list[Path]:
    """What the site is built from: config, docs pages, hooks, lessons, docstrings."""
    paths = [REPO / "mkdocs.yml", REPO / "package.json", REPO / "package-lock.json"]
    paths += [p for p in (REPO / "docs").rglob("*")
              if p.is_file() and "lessons" not in p.relative_to(REPO / "docs").parts]
    paths += list((REPO / "lessons").glob("*.py")) + list((REPO / "auvlab").rglob("*.py"))
    return [p for p in paths if p.is_file() and "__pycache__" not in p.parts]


def site_is_stale() -> bool:
    index = SITE / "index.html"
    if not index.is_file():
        return True
    built = index.stat().st_mtime
    return any(p.stat().st_mtime > built for p in _sources())


@pytest.fixture(scope="module")
def chromium() -> str:
    exe = os.environ.get("AUVLAB_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(exe).is_file():
        _fail_or_skip("Chromium not found (apt-get install -y chromium)")
    return exe


@pytest.fixture(scope="module")
def site(chromium) -> Path:
    if site_is_stale():
        if shutil.which("mkdocs") is None and not _module_available("mkdocs"):
            _fail_or_skip('mkdocs not installed (pip install ".[docs]")')
        env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
        proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict"], cwd=REPO,
                              env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT)
        if proc.returncode != 0:
            if "MathJax" in proc.stderr and "npm ci" in proc.stderr and not REQUIRED:
                pytest.skip("MathJax (npm) not installed: npm ci")
            pytest.fail("mkdocs build --strict failed:\n" + proc.stderr[-4000:])
    return SITE


def _module_available(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


@pytest.fixture(scope="module")
def server(site):
    handler = functools.partial(_QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    """Serves the site silently and remembers what was missing (a 404 is a broken page)."""

    missing: list[str] = []

    def log_message(self, format, *args):  # noqa: A002 - the base class's name
        pass

    def log_request(self, code="-", size="-"):
        if str(getattr(code, "value", code)) == "404":
            _QuietHandler.missing.append(self.path)


def run_chromium(exe: str, url: str, *extra: str) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="auvlab-chromium-") as profile:
        return subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *extra, url],
                              capture_output=True, text=True, timeout=PAGE_TIMEOUT)


def dump_dom(exe: str, url: str) -> Node:
    """The DOM after MathJax ran; fails if the page asked the server for a missing file."""
    _QuietHandler.missing.clear()
    for budget in (VIRTUAL_TIME_MS, 4 * VIRTUAL_TIME_MS):
        proc = run_chromium(exe, url, f"--virtual-time-budget={budget}", "--dump-dom")
        assert proc.returncode == 0, proc.stderr[-2000:]
        root = parse(proc.stdout)
        html = root.find_all("html")
        if html and html[0].attrs.get("data-mathjax"):
            break
    missing = [p for p in _QuietHandler.missing if not p.endswith("favicon.ico")]
    assert not missing, f"{url} requested files the site does not have: {missing[:5]}"
    return root


# -- the checks -----------------------------------------------------------------------


def check_static_page(path: Path) -> None:
    """The served file: every script/stylesheet local, no empty src (nothing from a CDN)."""
    root = parse(path.read_text(encoding="utf-8"))
    for node in root.find_all("script") + root.find_all("link"):
        ref = node.attrs.get("src" if node.tag == "script" else "href")
        if node.tag == "link" and node.attrs.get("rel") not in ("stylesheet", "preload",
                                                                  "modulepreload"):
            continue
        if ref is None:
            continue
        assert ref.strip(), f"{path}: empty <{node.tag}> reference"
        assert not re.match(r"^(https?:)?//", ref), f"{path}: loads {ref} from the network"
    glued = [n.text()[:80] for n in root.find_all(cls="arithmatex") if "$" in n.text()]
    assert not glued, f"{path}: a formula holds a stray $ (two $$ blocks glued?): {glued[:3]}"
    assert not root.find_all(cls="jp-Mermaid"), \
        f"{path}: a mermaid diagram, which nbconvert renders from a CDN; draw it otherwise"


def check_maths(root: Node, page: str, source: str) -> int:
    html = root.find_all("html")[0]
    state = html.attrs.get("data-mathjax")
    assert state == "done", f"{page}: MathJax did not finish (data-mathjax={state!r})"
    errors = [n.attrs.get("data-mjx-error", "?") for n in root.find_all("mjx-merror")]
    assert not errors, f"{page}: TeX errors: {errors[:5]}"
    untypeset = [n.text()[:80] for n in root.find_all(cls="arithmatex")
                 if not n.find_all("mjx-container")]
    assert not untypeset, f"{page}: formulas left as TeX: {untypeset[:5]}"
    typeset = len(root.find_all("mjx-container"))
    if MATHS_IN_SOURCE.search(source):
        assert typeset > 0, f"{page}: the source has maths, the page shows none typeset"
    body = root.find_all("body")[0]
    text = visible_text(body)  # the article and the navigation (a lesson's TOC has maths)
    for delimiter in RAW_DELIMITERS:
        at = text.find(delimiter)
        assert at < 0, f"{page}: raw {delimiter!r} in the visible text: ...{text[at-60:at+60]!r}"
    return typeset


def _markdown_of_lesson(path: Path) -> str:
    lines = path.read_text(encoding="utf-8").splitlines()
    out, in_md = [], False
    for line in lines:
        if line.startswith("# %%"):
            in_md = "[markdown]" in line
        elif in_md:
            out.append(line.removeprefix("# ").removeprefix("#"))
    return "\n".join(out)


@pytest.mark.parametrize("page", STAGE_PAGES)
def test_stage_page_renders(page, chromium, site, server):
    built = site / page / "index.html"
    assert built.is_file(), f"{built} not built (is {page}.md in the nav of mkdocs.yml?)"
    check_static_page(built)
    source = (REPO / "docs" / f"{page}.md").read_text(encoding="utf-8")
    root = dump_dom(chromium, f"{server}/{page}/")
    typeset = check_maths(root, page, source)
    if page in ("theory", "mpc"):  # the pages that are mostly maths
        assert typeset >= 20, f"{page}: only {typeset} formulas typeset"


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_lesson_page_renders_with_figures(lesson, chromium, site, server):
    built = site / "lessons" / lesson.stem / "index.html"
    assert built.is_file(), f"{built} not built"
    check_static_page(built)
    root = dump_dom(chromium, f"{server}/lessons/{lesson.stem}/")
    check_maths(root, lesson.stem, _markdown_of_lesson(lesson))
    outputs = root.find_all(cls="jp-OutputArea-output")
    assert outputs, f"{lesson.stem}: no cell outputs (was the lesson executed?)"
    figures = [img.attrs.get("src", "") for img in root.find_all("img")
               if img.attrs.get("src", "").startswith("data:image/png")
               or (img.attrs.get("src", "").endswith(".png")
                   and (built.parent / img.attrs["src"]).is_file())]
    assert figures, f"{lesson.stem}: no figure shown on the page"


def test_mathjax_is_served_locally(site):
    script = site / "assets" / "mathjax" / "tex-chtml.js"
    fonts = list((site / "assets" / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2")
                 .glob("*.woff"))
    assert script.is_file() and script.stat().st_size > 500_000
    assert len(fonts) > 10


def test_the_parser_sees_what_a_reader_sees():
    root = parse('<html><body><article><p>a <code>$x$</code> <span class="arithmatex">'
                 '<mjx-container>\\(y\\)</mjx-container></span> b \\(z</p>'
                 '<div class="clipboard-copy-txt">$$</div><img src="x.png"></article>'
                 '</body></html>')
    text = visible_text(root.find_all("article")[0])
    assert "$x$" not in text and "\\(y" not in text and "$$" not in text
    assert "\\(z" in text and "a" in text and "b" in text
    assert len(root.find_all("img")) == 1 and root.find_all(cls="arithmatex")[0].find_all(
        "mjx-container")
