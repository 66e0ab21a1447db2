site_name: pinflex
site_description: Dynamics of rigid-flexible coupled parallel robots
copyright: BSD-3-Clause, pinflex developers
docs_dir: docs
exclude_docs: |
  /spec/
  /report/*.md
  /report/*.json
  /report/*.toml
  /mode_shape.py
  /hooks.py
  /griffe_roles.py
  /notebooks/*.py
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks.py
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
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            filters: ["!^_"]
            extensions:
              - docs/griffe_roles.py:SphinxRoles
  - mkdocs-jupyter:
      execute: false
      include: ["notebooks/*.ipynb"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Robot file: robot-file.md
  - URDF extension: urdf-extension.md
  - Command line: cli.md
  - Physics: physics.md
  - python-control and scipy: interop.md
  - Tutorials: tutorials.md
  - Notebook: notebooks/quickstart.ipynb
  - API reference:
      - api/index.md
      - Linear models: api/linear.md
      - Robot models: api/rigid.md
      - The linear Delta: api/delta.md
      - Coupled system: api/coupled.md
      - Results on disk: api/results.md
