"""mkdocs hook (``hooks:`` in mkdocs.yml): offline maths and executed lessons.

* MathJax comes from the npm registry (``package.json`` pins the version, ``npm ci``
  installs it into ``node_modules/``). ``on_files`` adds the parts of its es5 build the
  site needs to the site's files, so mkdocs copies them to ``assets/mathjax/`` and every
  page loads the renderer from a relative path; no page needs the network. The build
  stops with the command to run when the package is missing or is not the pinned version.
* Font Awesome 4 (npm too) is served from ``assets/font-awesome/`` for the same reason:
  matplotlib's HTML animations (``Animation.to_jshtml``) link its stylesheet from a CDN
  for their play/step buttons, and ``on_post_page`` points that link at the local copy.
* Lesson pages are notebooks converted by mkdocs-jupyter, whose template adds its own
  MathJax 2 loader (an empty ``<script src="">`` with the default options, a CDN script
  otherwise). ``on_post_page`` removes that block: the site-wide loader of mkdocs.yml
  (``extra_javascript``) typesets lesson pages with the same local MathJax.
* Before the lessons execute, ``on_config`` sets the environment their kernels inherit:
  ``AUVLAB_HEADLESS=1`` (sliders fall back to static figures), ``AUVLAB_LESSON_OUTPUT``
  (a temporary folder for the PNGs the lessons save, removed after the build) and the
  inline matplotlib backend (CI exports ``MPLBACKEND=Agg``, which would keep every figure
  out of the page). ``on_post_build`` (and ``on_shutdown``, after a failed build) restore
  the previous values and remove the folder.
"""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import tempfile
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files
from mkdocs.utils import get_relative_url

log = logging.getLogger("mkdocs.hooks.auvlab")

REPO = Path(__file__).resolve().parents[2]
PACKAGE_JSON = REPO / "package.json"
NODE_MODULES = REPO / "node_modules"
MATHJAX = NODE_MODULES / "mathjax"
SITE_DIR = "assets/mathjax"
INSTALL = f"cd {REPO} && npm ci"

# The combined TeX-input / CommonHTML-output build and what it loads on demand: TeX
# extensions (autoload), the CHTML fonts, the menu and the accessibility parts.
PARTS = ("tex-chtml.js", "input/tex/extensions", "output/chtml/fonts/woff-v2", "ui", "a11y",
         "sre", "../LICENSE")

# other npm packages the site serves: package -> (files or folders, site folder)
STATIC = {"font-awesome": (("css/font-awesome.min.css", "fonts"), "assets/font-awesome")}
# CDN links in generated pages -> the local file that replaces them
CDN_REWRITES = (
    (re.compile(r"https?://maxcdn\.bootstrapcdn\.com/font-awesome/4\.\d+\.\d+/css/"
                r"font-awesome(?:\.min)?\.css"), "assets/font-awesome/css/font-awesome.min.css"),
)

# what nbconvert's base/mathjax.html.j2 macro writes into every notebook page
NBCONVERT_MATHJAX = re.compile(r"<!-- Load mathjax -->.*?<!-- End of mathjax configuration -->",
                               re.DOTALL)

_saved_env: dict[str, str | None] = {}
_lesson_output: str | None = None


def _pinned_version() -> str:
    try:
        return json.loads(PACKAGE_JSON.read_text(encoding="utf-8"))["dependencies"]["mathjax"]
    except (OSError, KeyError, ValueError) as exc:
        raise PluginError(f"auvlab docs: cannot read the MathJax pin from {PACKAGE_JSON}: {exc}")\
            from exc


def _installed_version(package: Path | None = None) -> str | None:
    folder = MATHJAX if package is None else package
    try:
        return json.loads((folder / "package.json").read_text(encoding="utf-8"))["version"]
    except (OSError, KeyError, ValueError):
        return None


def check_static(name: str) -> Path:
    """The installed folder of npm package ``name``, checked against its pin."""
    pinned = json.loads(PACKAGE_JSON.read_text(encoding="utf-8"))["dependencies"].get(name)
    folder = NODE_MODULES / name
    installed = _installed_version(folder)
    if installed is None or installed != pinned:
        raise PluginError(
            f"auvlab docs: npm package {name} {pinned} is not installed in {folder} "
            f"(found {installed}). Install it with: {INSTALL}")
    return folder


def check_mathjax() -> Path:
    """The es5 folder of the installed, pinned MathJax; PluginError naming the fix otherwise."""
    pinned = _pinned_version()
    installed = _installed_version()
    es5 = MATHJAX / "es5"
    if installed is None or not (es5 / PARTS[0]).is_file():
        raise PluginError(
            f"auvlab docs: MathJax {pinned} (npm) is not installed in {MATHJAX}; "
            f"the docs bundle it instead of loading a CDN. Install it with: {INSTALL}")
    if installed != pinned:
        raise PluginError(
            f"auvlab docs: node_modules has MathJax {installed}, package.json pins {pinned}. "
            f"Reinstall with: {INSTALL}")
    return es5


def _set_env(name: str, value: str) -> None:
    if name not in _saved_env:
        _saved_env[name] = os.environ.get(name)
    os.environ[name] = value


def on_config(config):
    global _lesson_output
    check_mathjax()
    for name in STATIC:
        check_static(name)
    if _lesson_output is None:
        _lesson_output = tempfile.mkdtemp(prefix="auvlab-docs-lessons-")
    _set_env("AUVLAB_LESSON_OUTPUT", _lesson_output)
    _set_env("AUVLAB_HEADLESS", "1")
    _set_env("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    return config


def on_files(files: Files, config) -> Files:
    es5 = check_mathjax()
    added = 0
    for part in PARTS:
        source = es5 / part
        if source.is_dir():
            pairs = [(p, p.relative_to(es5).as_posix()) for p in sorted(source.rglob("*"))
                     if p.is_file()]
        else:  # tex-chtml.js, and the licence one folder up
            pairs = [(source, source.name)]
        for path, rel in pairs:
            files.append(File.generated(config, f"{SITE_DIR}/{rel}", abs_src_path=str(path)))
            added += 1
    for name, (parts, site_dir) in STATIC.items():
        folder = check_static(name)
        for part in parts:
            source = folder / part
            paths = sorted(p for p in source.rglob("*") if p.is_file()) if source.is_dir() \
                else [source]
            for path in paths:
                rel = path.relative_to(folder).as_posix()
                files.append(File.generated(config, f"{site_dir}/{rel}", abs_src_path=str(path)))
                added += 1
    log.debug("auvlab docs: %d MathJax files added under %s", added, SITE_DIR)
    return files


def on_post_page(output: str, page, config) -> str:
    for pattern, local in CDN_REWRITES:
        if page is not None and pattern.search(output):
            output = pattern.sub(get_relative_url(local, page.url), output)
    if "Load mathjax" not in output:
        return output
    output, removed = NBCONVERT_MATHJAX.subn("", output)
    if removed == 0:
        raise PluginError(f"auvlab docs: {page.file.src_uri}: mkdocs-jupyter's MathJax block "
                          "changed shape; update NBCONVERT_MATHJAX in docs/hooks/mathjax.py")
    return output


def on_post_build(config) -> None:
    _restore()


def on_shutdown() -> None:
    _restore()


def _restore() -> None:
    """The environment as it was before on_config, and the lessons' figure folder removed
    (the pages already hold the figures inline)."""
    global _lesson_output
    for name, value in _saved_env.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value
    _saved_env.clear()
    if _lesson_output is not None:
        shutil.rmtree(_lesson_output, ignore_errors=True)
        _lesson_output = None
