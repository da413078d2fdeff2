"""Where a file came from: package version and git commit, library versions, threads, time."""

from __future__ import annotations

import platform
import subprocess
import time
from pathlib import Path
from typing import Any

from bedload.version import __version__

_SOURCE = Path(__file__).resolve().parents[3]


def git_commit(directory: Path = _SOURCE) -> str:
    """Commit of the source checkout (suffix ``-dirty`` with uncommitted changes), or "unknown"."""
    try:
        commit = subprocess.run(
            ["git", "-C", str(directory), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(directory), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + ("-dirty" if dirty else "")


def thread_count() -> int:
    """Threads numba uses in this process."""
    import numba

    return int(numba.get_num_threads())


def provenance() -> dict[str, Any]:
    """Attributes every file written by the package carries."""
    import h5py
    import numba
    import numpy
    import scipy

    return {
        "package_version": __version__,
        "git_commit": git_commit(),
        "python_version": platform.python_version(),
        "numpy_version": numpy.__version__,
        "numba_version": numba.__version__,
        "scipy_version": scipy.__version__,
        "h5py_version": h5py.__version__,
        "hdf5_version": h5py.version.hdf5_version,
        "threads": thread_count(),
        "hostname": platform.node(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
