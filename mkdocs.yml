site_name: lowdisc + bdpt
site_description: >-
  Numba-accelerated quasi-Monte Carlo sampling, discrepancy, and a bidirectional path
  tracer that measures what a sampler does to a real light-transport integral.
docs_dir: docs
site_dir: site
exclude_docs: |
  *.py
  __pycache__/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-4, name: Light mode}

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences

hooks:
  - docs/hooks.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

plugins:
  - search
  - autorefs
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            extensions:
              - docs/griffe_rst.py:RstToMarkdown
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            heading_level: 2
            docstring_section_style: table

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Theory:
      - theory/index.md
      - Constructions: theory/constructions.md
      - Randomized QMC: theory/randomization.md
      - Discrepancy: theory/discrepancy.md
      - Light transport: theory/rendering.md
  - Gallery: gallery.md
  - The paper's experiments: reproduction/index.md
  - Command line: cli.md
  - Scene files: scenes.md
  - Testing your samplers: testing.md
  - API reference:
      - api/index.md
      - Constructions: api/constructions.md
      - Randomizations: api/randomizations.md
      - Estimation: api/estimation.md
      - Discrepancy: api/discrepancy.md
      - Samplers: api/samplers.md
      - lowdisc.testing: api/testing.md
      - Output files: api/files.md
      - Command line: api/cli.md
      - bdpt: api/bdpt.md
      - bdpt.experiments: api/experiments.md
