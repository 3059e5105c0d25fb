site_name: hexa_gym
site_description: A Gymnasium + PyBullet testbed for a passively tilted, fully actuated hexarotor, with ADRC + SMESO, SMC, PD and an RL residual
docs_dir: docs
strict: true

theme:
  name: material
  font: false  # no Google Fonts request: the system fonts, and a site that works offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Quick start: quickstart.md
  - The environment: environment.md
  - Controllers: controllers.md
  - Disturbances: disturbances.md
  - Your own env: own-env.md
  - Many vehicles: vector.md
  - RL residual: rl.md
  - Evaluation:
      - evaluation.md
      - Plug-ins: plugins.md
      - The report: report.md
  - Robustness maps: robustness.md
  - Speed: speed.md
  - Architecture: architecture.md
  - Paper notes: paper-notes.md
  - Changes: changes.md
  - API reference: reference/

exclude_docs: |
  *.py

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_numpy_fixes.py:NumpyFixes
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_symbol_type_heading: true
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            filters: ["!^_"]

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

markdown_extensions:
  - attr_list
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
