# The documentation site: `make docs` (mkdocs build --strict into site/).
site_name: dnfsim
site_description: >-
  A kinematic dipolar-navigation-function controller flown on JSBSim fixed-wing dynamics,
  beside its kinematic twin and the assumption ladder between them.
docs_dir: docs
site_dir: site
exclude_docs: |
  api/SUMMARY.md
  *.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-4, name: Light mode}

nav:
  - Home: index.md
  - Architecture: architecture.md
  - Guide:
      - What a run reports: results.md
      - Scenario files: scenario-files.md
      - Batches: batches.md
      - The suite and its scoreboard: suite.md
      - Foxglove and the channels: foxglove.md
      - The inner loops: autopilot.md
      - Peer baselines: peers.md
  - Results:
      - Findings: findings.md
      - The suite's scoreboard: scoreboard.md
      - The full test split (c172p, envelope): scoreboard-test.md
      - Law cards:
          - cards/index.md
          - dnf: cards/dnf.md
          - pure-pursuit: cards/pure-pursuit.md
          - dnf-fixedwing: cards/dnf-fixedwing.md
          - l1: cards/l1.md
          - vector-field: cards/vector-field.md
          - potential-field: cards/potential-field.md
          - planned: cards/planned.md
      - dnf-fixedwing: dnf-fixedwing.md
      - The safety layer: safety.md
  - Testing: testing.md
  - API reference: api/

validation:
  nav:
    omitted_files: info  # a page outside the nav still builds (and links to it are checked)
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_api.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_docstrings.py
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            merge_init_into_class: true
