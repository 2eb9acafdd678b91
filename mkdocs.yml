site_name: adeptsim
site_description: Vibration-aware trajectory design for an elastic five-bar pick-and-place robot
docs_dir: docs
# `make docs` builds into build/site (git-ignored); `mkdocs serve` previews the site
site_dir: build/site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

# the case reference is generated from the case schema at build time (no plugin needed)
hooks:
  - docs/hooks/case_reference.py
  - docs/hooks/sphinx_roles.py
exclude_docs: |
  hooks/

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            heading_level: 3

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: getting_started.md
  - User guide:
      - Stages and commands: stages.md
      - Case reference: case_reference.md
      - Artefacts and the store: artifacts.md
      - Metrics of simulate: metrics.md
      - Nomenclature: nomenclature.md
  - Studies:
      - Optimisation and sweeps: studies.md
  - Vibration suppression:
      - Input shapers and the jerk-limited law: shaping.md
      - Time-optimal laws on the elastic robot: elastic_optimal.md
  - Closed-loop control: control.md
  - Model and validation:
      - The simulation model: model.md
      - Thesis reproduction: thesis_reproduction.md
      - The thesis as adeptsim reads it: thesis_account.md
      - Distal links that bend: distal_bending.md
      - The finite-element check: fe_check.md
      - Convergence and printed-value checks: convergence.md
  - Engineering:
      - The engine: engine.md
      - Benchmarks: benchmarks.md
  - Python API: api.md
