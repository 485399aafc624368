# The gates of .ci/run, run on each commit: `pip install -e ".[dev]" && pre-commit install`.
# Local hooks with the venv's tools (the versions pyproject.toml pins), no hook repository to fetch.
# `pre-commit run --all-files` runs them on the whole tree; the docs build is a manual stage
# (`pre-commit run --hook-stage manual sphinx`), .ci/run always builds it.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy (.ci/typecheck, the whole package)
        entry: .ci/typecheck
        language: system
        pass_filenames: false
        files: ^(t3kr|control|identification|urdf)/.*\.py$|^pyproject\.toml$
      - id: sphinx
        name: sphinx-build -W (docs)
        entry: sphinx-build -q -W --keep-going -b html docs docs/_build/html
        language: system
        pass_filenames: false
        stages: [manual]
