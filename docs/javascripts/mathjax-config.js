// MathJax 3 settings for every page of the site. The renderer itself is the npm package
// pinned in package.json, copied to assets/mathjax/ by docs/hooks/mathjax.py (no CDN).
//
// One maths syntax everywhere: $...$ inline and $$...$$ display.
// * Markdown pages: pymdownx.arithmatex (generic mode) turns them into \(...\) and \[...\]
//   inside span/div.arithmatex before the page reaches the browser.
// * Lesson pages: nbconvert leaves the $ and $$ of the markdown cells as they are.
// Both are typeset; code (pre, code) and the hidden copy-to-clipboard text of the notebook
// cells are skipped, and so are the site's header, search and footer. The navigation is
// typeset: a lesson's table of contents repeats its headings, maths included.
// When typesetting has finished, <html> gets data-mathjax="done" (or "error"); the browser
// test (tests/test_docs_browser.py) waits for it.
window.MathJax = {
  tex: {
    inlineMath: [["$", "$"], ["\\(", "\\)"]],
    displayMath: [["$$", "$$"], ["\\[", "\\]"]],
    processEscapes: true,
    processEnvironments: true,
  },
  options: {
    ignoreHtmlClass: "tex2jax_ignore|mathjax_ignore|clipboard-copy-txt|md-header|md-search|md-footer",
    processHtmlClass: "tex2jax_process|mathjax_process|arithmatex",
  },
  startup: {
    pageReady() {
      const root = document.documentElement;
      return MathJax.startup.defaultPageReady().then(
        () => { root.dataset.mathjax = "done"; },
        (err) => { root.dataset.mathjax = "error"; console.error(err); },
      );
    },
  },
};
