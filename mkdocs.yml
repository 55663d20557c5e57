site_name: swarmsmc
site_description: Decentralized UAV swarm control with potential functions and sliding modes, in Rust
docs_dir: docs
site_dir: target/site
strict: true
theme:
  name: material
  features: [navigation.sections, navigation.top, content.code.copy]
hooks:
  - tools/docs_hooks.py
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Tutorials:
      - Your own scenario: tutorials/scenario.md
      - Formations: tutorials/formations.md
      - Step-wise control and run-time changes: tutorials/runtime.md
      - A Monte Carlo sweep with pandas: tutorials/montecarlo.md
      - Big swarms and vehicles that hover: tutorials/physics.md
      - What each UAV knows: tutorials/decentralized.md
      - Keeping UAVs apart: tutorials/safety.md
      - Flying in three dimensions: tutorials/terrain.md
  - Guides:
      - Sweeps and Monte Carlo: sweeps.md
      - Changing a run in flight: runtime.md
      - "Decentralized in fact: sensing, links, consensus": decentralized.md
      - "Guaranteed separation: the safety filter": safety.md
      - Physics options (lattice, loiter, slots): physics.md
      - Learning environments: envs.md
      - The HTML viewer: viewer.md
      - Three dimensions: 3d.md
  - Reference:
      - Scenario files: scenario.md
      - Python API: api.md
  - The paper:
      - Departures from the paper: paper.md
      - Reproduction of §5: reproduce/report.md
  - Benchmarks: benchmarks.md
