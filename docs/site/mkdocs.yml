# The documentation site (MkDocs + Material), built from the pages in docs/ as they are:
#   pip install -e ".[docs]"
#   mkdocs serve -f docs/site/mkdocs.yml           # http://127.0.0.1:8000, rebuilt on every save
#   mkdocs build --strict -f docs/site/mkdocs.yml  # into build/site/ (ignored by git); tests/test_docs_site.py runs it
# The config lives in docs/site/ because the repository's top level holds no more files, and MkDocs wants
# its config outside the pages' folder (here one level down, excluded from the pages).
site_name: lacectl
site_description: Control research for robotic shoe tying
docs_dir: ..
site_dir: ../../build/site
exclude_docs: |
  /site/
  __pycache__/
hooks:
  - hooks.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    primary: blue grey
nav:
  - Home: index.md
  - Tutorials:
      - Simulate a shoe: tutorial-simulate.md
      - Compare policies: tutorial-policies.md
      - CMA-ES search: tutorial-search.md
      - Learn an AIS: tutorial-ais.md
      - AIS-MPC: tutorial-mpc.md
      - Replay an episode in 3-D: replay.md
  - Scene model and deviations: scene-model.md
  - Knots: knots.md
  - Two iiwa arms: arms.md
  - Results: results.md
  - Model-free RL baselines: rl-baselines.md
  - Writing a backend: writing-a-backend.md
  - Architecture: architecture.md
  - Files from others: security.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [../.., ../../backends]
          options:
            docstring_style: google
            show_root_heading: true
            show_source: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
