"""What grid a run can hold: numpy's addressable size and this machine's memory.

The grid (``bedload.grid.Grid``) refuses a cell count beyond these limits before it allocates
anything; the config (``bedload.config``) checks a config's derived cell count against them.
"""

from __future__ import annotations

import os

MAX_CELLS = 2**60
"""Most grid cells a config may ask for: one float64 field of more cells exceeds the 2**63
bytes numpy can address."""

BYTES_PER_CELL = 200
"""Lower bound of the memory one grid cell takes in a run: the fluid model alone holds about
300 bytes per cell on a 16³ grid (ghost layers included), before the IBM and the solvers."""


def machine_memory() -> int | None:
    """Physical memory of this machine in bytes (``None`` where the OS does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def cell_count_problem(cells: float) -> str | None:
    """Why numpy cannot address a grid of ``cells`` cells, or ``None`` if it can."""
    if cells <= MAX_CELLS:
        return None
    shown = f"{float(cells):.3g}" if cells < 1e300 else "more than 1e300"
    return f"{shown} grid cells; allowed: at most 2**60 (what numpy can address)"


def grid_size_problem(cells: float) -> str | None:
    """Why a grid of ``cells`` cells cannot be run on this machine, or ``None`` if it can be."""
    if (problem := cell_count_problem(cells)) is not None:
        return problem
    memory = machine_memory()
    if memory is not None and cells * BYTES_PER_CELL > memory:
        return (f"{cells:.3g} grid cells need at least {cells * BYTES_PER_CELL / 2**30:.3g} GiB "
                f"({BYTES_PER_CELL} bytes per cell); this machine has {memory / 2**30:.3g} GiB")
    return None
