site_name: rpfc
site_description: Robust Predictive Functional Control (PFC/RPFC) for square linear plants and quadrotor flight
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false  # links to page.html: the built site browses straight from disk (file:)
exclude_docs: |
  *.py

theme:
  name: material
  font: false            # no Google Fonts download: the build and the site work offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - griffe_sphinx                     # "#:" comments above constants as docstrings
              - docs/griffe_sphinx_roles.py       # :func:`x` roles as links
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            filters: public
            show_if_no_docstring: true
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

nav:
  - Home: index.md
  - User guide:
      - Designing a controller: guide/design.md
      - Flying the quadrotor: guide/simulate.md
      - Your own plant: guide/own-plant.md
      - Reproducing the paper: guide/reproduce.md
      - Campaigns: guide/campaigns.md
      - Saturation and anti-windup: guide/saturation.md
      - C export: guide/export-c.md
      - How does RPFC compare?: guide/compare.md
      - Performance: guide/performance.md
      - The IEEE lockstep ratio: guide/performance-lockstep.md
      - Reports and replays: guide/report.md
      - Tuning PFC and RPFC: guide/tuning.md
      - Crazyflie: guide/crazyflie.md
  - Reference:
      - Conventions: conventions.md
      - Equation map: equations.md
      - Readings and errata: readings.md
      - Fidelity (Tables 5-6): fidelity.md
      - Statuses and exit codes: failures.md
      - What stays on disk: disk.md
      - File reference: files.md
      - "Data files: columns and units": data-columns.md
  - API:
      - Overview: api/index.md
      - rpfc.control: api/control.md
      - rpfc.linear: api/linear.md
      - rpfc.analysis: api/analysis.md
      - rpfc.quadrotor: api/quadrotor.md
      - rpfc.sim: api/sim.md
      - rpfc.schema: api/schema.md
      - rpfc.campaign: api/campaign.md
      - rpfc.codegen: api/codegen.md
      - rpfc.report: api/report.md
      - rpfc.baselines: api/baselines.md
      - rpfc.crazyflie: api/crazyflie.md
      - rpfc.tuning: api/tuning.md
      - rpfc.errors, io and cli: api/errors.md
  - Changelog: changelog.md
