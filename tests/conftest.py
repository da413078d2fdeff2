"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def write_config(tmp_path: Path):
    """Write TOML text to a file in ``tmp_path`` and return its path."""

    def write(text: str, name: str = "case.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


BEDLOAD_MINIMAL = """
[scene]
kind = "bedload_couette"
[run]
t_end = 10.0
"""


def run_file_datasets(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of an HDF5 file by its path (what a bit-for-bit comparison of run files
    compares)."""
    out: dict[str, np.ndarray] = {}

    def keep(key: str, obj: object) -> None:
        if isinstance(obj, h5py.Dataset):
            out[key] = obj[()]

    with h5py.File(path, "r") as f:
        f.visititems(keep)
    return out
