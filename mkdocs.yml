site_name: auvlab
site_description: IPSO path planning and LTV-MPC / ADSMC path following of an underactuated AUV, stage by stage
docs_dir: docs
site_dir: build/site  # /build/ is git-ignored
strict: true
theme:
  name: material
  font: false  # no Google Fonts: the site needs no network at view time
  features:
    - navigation.sections
markdown_extensions:
  - tables
  - admonition
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
# MathJax from npm (package.json, `npm ci`), copied to assets/mathjax/ by the hook below;
# the config must come first. Lesson pages use the same loader (the hook removes the one
# mkdocs-jupyter writes).
extra_javascript:
  - javascripts/mathjax-config.js
  - assets/mathjax/tex-chtml.js
extra_css:
  - stylesheets/maths.css
hooks:
  - docs/hooks/mathjax.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
  - mkdocs-jupyter:
      include: ["lessons/[0-9]*.py"]
      # run every lesson at build time (python3 kernel, cwd = repo root; the hook sets
      # AUVLAB_HEADLESS, AUVLAB_LESSON_OUTPUT and the inline backend); a lesson that raises
      # fails the build. The cache is keyed on the lesson's text: an unchanged lesson is
      # not re-run by a local rebuild (CI starts clean).
      execute: true
      kernel_name: python3
      allow_errors: false
      cache_dir: build/mkdocs-jupyter-cache  # git-ignored
      include_source: true
      ignore_h1_titles: false
exclude_docs: |
  scripts/
  hooks/
  lessons/__pycache__/
nav:
  - Home: index.md
  - Architecture: architecture.md
  - Theory:
      - Planning: planning.md
      - Vehicle, errors, target, ADSMC: theory.md
      - MPC: mpc.md
      - Waves: waves.md
      - Metrics: metrics.md
      - Sweep: sweep.md
      - FMU: fmu.md
  - Reference:
      - Symbols: symbols.md
      - Parameters: parameters.md
      - Command line: cli.md
      - Results files: results.md
      - Guarantees: guarantees.md
      - API: api.md
  - Lessons:
      - 01 Spline paths: lessons/01_spline_paths.py
      - 02 Planning: lessons/02_planning.py
      - 03 REMUS 100 model: lessons/03_remus100_model.py
      - 04 Guidance model: lessons/04_guidance_model.py
      - 05 LTV-MPC with cvxpy: lessons/05_ltv_mpc_cvxpy.py
      - 06 ADSMC loops: lessons/06_adsmc_loops.py
      - 07 Cascade stability: lessons/07_cascade_stability.py
      - 08 LOS vs MPC in waves: lessons/08_los_vs_mpc_waves.py
      - 09 The FMU: lessons/09_fmu.py
      - 10 The pitch oscillation: lessons/10_pitch_oscillation.py
      - 11 Co-simulation: lessons/11_cosimulation.py
