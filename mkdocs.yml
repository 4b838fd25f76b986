# API reference built from the docstrings (mkdocs + mkdocstrings; griffe reads the sources, nothing is
# imported): .venv/bin/mkdocs build -d artifacts/site   (`make docs`; CI builds it with --strict off,
# the other docs/ pages link into the code tree)
site_name: DMF Lab
docs_dir: docs
site_dir: artifacts/site
nav:
  - Architecture: architecture.md
  - HTTP API: api.md
  - Numerics: numerics.md
  - Reference:
      - dmflab: reference/dmflab.md
      - Models: reference/models.md
      - Solvers: reference/solvers.md
      - Analyses: reference/analyses.md
      - Measurements: reference/measurements.md
      - Diagnosis and calibration: reference/diagnosis.md
      - Server settings: reference/settings.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [backend]
          options:
            docstring_style: null
            show_source: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
