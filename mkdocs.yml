# The documentation site: `make docs` builds it into site/ with `mkdocs build --strict`.
# The generated parts (controllers, the scenario schema, each command's --help) are put in by
# scripts/docs_pages.py, the hook below, from the code at build time.
site_name: syntrack
site_description: Trajectory-tracking control of differential-drive robots
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false
hooks:
  - scripts/docs_pages.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    scheme: default
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            show_root_heading: true
            heading_level: 4
            members_order: source
            filters: ["!^_"]
            docstring_style: google
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Commands:
      - The command line: commands/index.md
      - run: commands/run.md
      - compare: commands/compare.md
      - montecarlo: commands/montecarlo.md
      - tune: commands/tune.md
      - bound: commands/bound.md
      - animate: commands/animate.md
      - scenarios and show: commands/scenarios.md
      - export-c and export-vectors: commands/export-c.md
      - ros: commands/ros.md
      - score: commands/score.md
      - identify: commands/identify.md
  - Scenarios:
      - Scenario files: scenario-files.md
      - The scenario schema: scenario-schema.md
  - Paths: paths.md
  - Controllers: controllers.md
  - Theory:
      - Paper notes: paper-notes.md
      - Baselines: baselines.md
      - Synergetic extensions: synergetic-extensions.md
      - The optimal yardstick: optimal.md
  - Realism: realism.md
  - Tuning: tuning.md
  - NMPC baseline: nmpc.md
  - Identification: identification.md
  - Deployment: deploy.md
  - ROS 2: ros2.md
  - Distributed: distributed.md
  - Speed: speed.md
  - The same bits on every machine: reproducibility.md
  - Architecture: architecture.md
  - Python API: api.md
