# The same checks as .ci/run, from the tools the dev install brings (no network):
#   pip install -e ".[dev]" && pre-commit install
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
      - id: mypy
        name: mypy (public API)
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
