# ruff with the project's settings (pyproject.toml [tool.ruff]) and jupytext's pairing of the
# notebooks with their text forms (pyproject.toml [tool.jupytext]); `pip install pre-commit &&
# pre-commit install` runs them on every commit. CI runs the same checks in scripts/test.sh and
# tests/notebooks/test_notebooks.py.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff
        entry: ruff check
        language: system
        types_or: [python, jupyter]
      - id: jupytext
        name: jupytext sync
        entry: jupytext --sync
        language: system
        files: ^notebooks/
        types_or: [python, jupyter]
