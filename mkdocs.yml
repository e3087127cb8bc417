site_name: suspensionlab
site_description: Vehicle active-suspension control research in Python
repo_name: suspensionlab
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Physics and vehicle models: guide/physics.md
      - The half and full car from Python: guide/cars.md
      - Roads: guide/roads.md
      - Actuators and sensors: guide/actuators.md
      - Controllers: guide/controllers.md
      - Environments: guide/envs.md
      - Training: guide/training.md
      - Sweeps on Ray: guide/sweeps.md
      - Evaluation and metrics: guide/evaluation.md
      - Comparison and the oracle: guide/comparison.md
      - Road preview: guide/preview.md
      - The comfort frontier: guide/frontier.md
      - Robustness: guide/robustness.md
      - Reliability: guide/reliability.md
      - Export: guide/export.md
      - To Simulink, CarSim and Modelica: guide/cosimulation.md
  - Results:
      - Overview: results/index.md
      - Table II: results/table-ii.md
      - The comfort frontier: results/frontier.md
      - The preview policy: results/preview.md
      - Half and full car: results/cars.md
      - Robustness: results/robustness.md
      - The algorithm table: results/algorithms.md
      - Speed: results/speed.md
  - Reproducing the paper: paper.md
  - Examples: examples.md
  - Reference:
      - Command line: reference/cli.md
      - Python API: reference/api.md
      - File formats: formats.md
  - Changelog: changelog.md

hooks:
  - docs/hooks/reference.py

theme:
  name: material
  font: false
  features:
    - navigation.sections
    - navigation.top
    - toc.follow
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
