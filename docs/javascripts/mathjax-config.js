// MathJax settings for pymdownx.arithmatex (generic mode). The MathJax script itself is
// not bundled: pages show the TeX source offline and typeset when MathJax is available.
window.MathJax = {
  tex: { inlineMath: [["\\(", "\\)"]], displayMath: [["\\[", "\\]"]], processEscapes: true },
  options: { ignoreHtmlClass: ".*|", processHtmlClass: "arithmatex" },
};
