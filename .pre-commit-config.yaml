# pre-commit hooks: the same checks as CI's `make lint`, run from this checkout's .venv (local hooks:
# nothing is downloaded, so they work offline). Install once: .venv/bin/pre-commit install
# The paths checked are the ones listed in pyproject.toml ([tool.ruff] include, [tool.mypy] files).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check
        language: system
        types: [python]
        pass_filenames: false   # ruff checks its configured list (a file passed by name is always checked)
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check
        language: system
        types: [python]
        pass_filenames: false
      - id: mypy
        name: mypy (strict on the listed files)
        # the whole configured list at once (mypy's result depends on the files checked together)
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
