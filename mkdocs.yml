site_name: spacebot
site_description: Model, simulate and control a free-flying space robot with a flexible appendage (virtual joint model)
repo_url: https://github.com/spacebot-dev/spacebot
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true
plugins:
  - search
  - mkdocs-jupyter:
      execute: true
      include: ["notebooks/*.ipynb"]
      include_source: true
      allow_errors: false
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The model and the equations: model.md
  - User guides:
      - "compare: the paper's experiment": guides/compare.md
      - "trial: one law, one log": guides/trial.md
      - "view: MeshCat in the browser": guides/view.md
      - "stability: the loop linearised": guides/stability.md
      - Sweeps and Monte Carlo: guides/sweeps.md
      - Baselines: guides/baselines.md
      - The 3-D servicers: guides/servicers.md
      - Speed and bench: guides/speed.md
      - Errors and data safety: guides/errors.md
  - Notebooks:
      - About the notebooks: notebooks.md
      - "01 The model": notebooks/01_model.ipynb
      - "02 Fig. 9": notebooks/02_fig9.ipynb
      - "03 Gains": notebooks/03_gains.ipynb
      - "04 The servicers": notebooks/04_orbit.ipynb
      - "05 Baselines": notebooks/05_baselines.ipynb
  - Architecture: architecture.md
  - API reference:
      - The public API: api/index.md
      - Model: api/model.md
      - Dynamics and estimation: api/core.md
      - Control: api/control.md
      - Simulation: api/sim.md
      - Analysis: api/analysis.md
      - Viewer: api/viz.md
      - Command line and files: api/apps.md
  - Development: development.md
  - Changelog: changelog.md
