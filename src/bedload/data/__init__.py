"""Data shipped with the package.

``reference/`` holds the published reference tables the validation cases compare with, each with
its publication in its header (see its README).
"""

from pathlib import Path

REFERENCE_DIR = Path(__file__).resolve().parent / "reference"
"""Folder of the published reference tables (CSV, ``#`` comment lines give the source)."""
