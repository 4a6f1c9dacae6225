# The documentation site: `make docs` builds it into site/ with warnings as errors
# (mkdocs --strict). The API reference comes from the docstrings (mkdocstrings), the
# tutorial is executed while the site builds (markdown-exec).
site_name: skyroute
site_description: Path planning for quadrotor UAVs
docs_dir: docs
exclude_docs: |
  _ext/
site_dir: site
strict: true
use_directory_urls: false
theme:
  name: mkdocs
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - API reference: api.md
  - Planners:
      - astar: planners/astar.md
      - GridSearcher (bare grids): planners/grid_search.md
      - theta_star: planners/theta_star.md
      - apf_classic: planners/apf_classic.md
      - apf_improved: planners/apf_improved.md
      - apf3d_planes: planners/apf3d_planes.md
      - hybrid: planners/hybrid.md
  - Maps and mission files: maps.md
  - Real places (GIS files): places.md
  - Online planning (Session, fly): session.md
  - Kilometre scale: scale.md
  - Architecture: architecture.md
markdown_extensions:
  - tables
  - fenced_code
  - toc:
      permalink: true
  - pymdownx.superfences:
      custom_fences:
        - name: python
          class: python
          validator: !!python/name:markdown_exec.validator
          format: !!python/name:markdown_exec.formatter
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - docs/_ext/doctest_blocks.py:DoctestBlocks
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
