# The docs site: `pip install -e ".[docs]" && mkdocs build --strict` (or `mkdocs serve`).
# tests/docs/test_site.py builds it strictly: every page in the navigation, no broken link
# or anchor.
site_name: AUH path following as FMI co-simulation
site_description: IELOS and COLOS guidance, the AUH plant and autopilot as FMUs, and their master
docs_dir: docs
site_dir: build/site
theme:
  name: material
  font: false   # the system's fonts: the site fetches nothing from the network
  features: [navigation.sections, navigation.top, navigation.indexes, content.code.copy,
             search.highlight]
plugins:
  - search
  - mkdocs-jupyter:
      include: ["examples/*.ipynb"]
      # the site shows the notebook as committed (no outputs); DOCS_EXECUTE_NOTEBOOK=true runs
      # it during the build (about a minute) to show its figures
      execute: !ENV [DOCS_EXECUTE_NOTEBOOK, false]
      include_source: true
hooks:
  - docs/scripts/mkdocs_hooks.py
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
exclude_docs: |
  currents/run_study.py
  scripts/
  examples/plant-swap/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started:
      - getting-started.md
      - The notebook: examples/getting-started.ipynb
  - Guidance laws:
      - guidance-laws.md
      - stability-and-gains.md
      - tuning.md
      - currents.md
  - The FMUs:
      - fmus.md
      - connector-contract.md
      - fmus/guidance.md
      - fmus/vehicle.md
      - fmus/kinematic_vehicle.md
      - fmus/autopilot.md
      - fmus/guidance_c.md
      - fmus/vehicle_c.md
      - fmus/autopilot_c.md
      - fmus/c_common.md
      - fmus/layout.md
      - plant-swap.md
  - In other tools:
      - other-tools.md
      - platforms-and-hosts.md
      - hosts.md
  - SSP:
      - ssp-reading.md
      - cases-in-hosts.md
  - Running:
      - master.md
      - fmi-support.md
      - campaigns.md
      - reliability.md
      - errors.md
  - Command line:
      - command-line.md
      - cli-reference.md
  - The paper:
      - reproducing.md
      - reproduction.md
  - Development:
      - architecture.md
      - tests.md
      - benchmark.md
      - figures.md
      - changelog.md
