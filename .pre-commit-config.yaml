# ruff with the project's settings (pyproject.toml [tool.ruff]); `pip install pre-commit &&
# pre-commit install` runs it on every commit. CI runs the same check in scripts/test.sh.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff
        entry: ruff check
        language: system
        types: [python]
