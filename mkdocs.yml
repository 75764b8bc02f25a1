site_name: hybrid-impedance
site_description: Robust variable hybrid impedance control (ABSMC-PID) of robot arms, simulated with Pinocchio
docs_dir: docs
strict: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - The method: method.md
  - How-tos:
      - Your robot: how-to/your-robot.md
      - Your controller: how-to/your-controller.md
      - Your trajectory: how-to/your-trajectory.md
      - Sweeps: how-to/sweeps.md
      - Tuning: how-to/tuning.md
      - Engines: how-to/engines.md
      - The viewer: how-to/viewer.md
      - Explore live: how-to/explore.md
  - Results:
      - results.md
      - Every arm on the wall: results/wall-arms.md
  - Testing: testing.md
  - API reference:
      - reference/index.md
      - model: reference/model.md
      - control: reference/control.md
      - plant: reference/plant.md
      - analysis: reference/analysis.md
      - experiments: reference/experiments.md
      - present: reference/present.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/griffe_exports.py:RootExports   # the root's names: no literal __all__
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
