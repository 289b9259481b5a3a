site_name: jaxspmhd
site_description: Differentiable, jit-compiled smoothed-particle MHD in JAX
strict: true
theme:
  name: material
nav:
  - Home: index.md
  - Method: method.md
  - Validation: validation.md
  - Performance: performance.md
  - Command line and formats: formats.md
  - Package layout: layout.md
  - Python API: api.md
  - Notebooks:
      - Quick start: notebooks/quickstart.ipynb
      - Roberts-flow dynamo: notebooks/roberts_flow.ipynb
      - Roberts-flow sensitivity: notebooks/roberts_sensitivity.ipynb
      - Rotating disk: notebooks/rotating_disk.ipynb
      - Brio-Wu shock tube: notebooks/brio_wu.ipynb
      - Orszag-Tang vortex: notebooks/orszag_tang.ipynb
      - Isolated galaxy: notebooks/galaxy.ipynb
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            show_root_heading: true
            heading_level: 3
            docstring_style: google
  - mkdocs-jupyter:
      execute: false
markdown_extensions:
  - toc:
      permalink: true
  - admonition
