"""The memory-bandwidth floor of a coupled step: a STREAM-like triad over the step's arrays.

A step of the coupled loop reads and writes its field arrays — the velocity, pressure,
explicit terms, predictor, work arrays of the fluid and the IBM's carried force — several
times per Runge–Kutta substep. Its floor here is one triad a = b + s c over each of them per
substep, timed on the same machine, in the same run and with the same threads as the step:
no step can be faster than reading every array it owns once and writing it once, three times.
``ms_per_step / floor_ms_per_step`` then says how many such passes a step costs.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np
from numba import njit, prange

SUBSTEPS = 3
"""Runge–Kutta substeps of a step (the fluid's low-storage RK3)."""


@njit(cache=True, parallel=True)
def triad(out: np.ndarray, a: np.ndarray, b: np.ndarray, scale: float) -> None:
    """out = a + scale · b over flat float64 arrays of one size (STREAM's triad)."""
    for i in prange(out.shape[0]):
        out[i] = a[i] + scale * b[i]


def field_arrays(model: Any, min_size: int) -> list[np.ndarray]:
    """The float64 arrays of at least ``min_size`` values that ``model`` and the bedload
    objects it holds own (attributes, and lists or tuples of them, two levels down), each once,
    flattened."""
    found: dict[int, np.ndarray] = {}

    def visit(obj: Any, depth: int) -> None:
        for value in vars(obj).values():
            items = value if isinstance(value, (list, tuple)) else (value,)
            for item in items:
                if (isinstance(item, np.ndarray) and item.dtype == np.float64
                        and item.size >= min_size and item.flags.c_contiguous):
                    found.setdefault(id(item), item.reshape(-1))
                elif (depth < 2 and hasattr(item, "__dict__") and not isinstance(item, type)
                      and type(item).__module__.startswith("bedload")):
                    visit(item, depth + 1)

    visit(model, 0)
    return list(found.values())


def step_floor(model: Any, min_size: int, repeats: int = 5) -> dict[str, float]:
    """The floor of one step of ``model`` (module docstring): ``floor_ms_per_step`` (the
    median of ``repeats`` passes, times ``SUBSTEPS``), the triad's bandwidth in GB/s, and how
    many arrays and bytes a pass streams."""
    arrays = field_arrays(model, min_size)
    if not arrays:
        raise ValueError(f"no float64 array of at least {min_size} values in the model")
    scratch = np.empty(max(a.size for a in arrays))
    pairs = list(zip(arrays, arrays[1:] + arrays[:1], strict=True))
    streamed = sum(3 * 8 * min(a.size, b.size) for a, b in pairs)

    def one_pass() -> float:
        start = time.perf_counter()
        for a, b in pairs:
            n = min(a.size, b.size)
            triad(scratch[:n], a[:n], b[:n], 1e-3)
        return time.perf_counter() - start

    one_pass()  # compilation, first touch of the scratch
    seconds = statistics.median(one_pass() for _ in range(repeats))
    return {"floor_ms_per_step": 1e3 * SUBSTEPS * seconds,
            "floor_bandwidth_GBps": streamed / seconds / 1e9,
            "floor_arrays": float(len(arrays)), "floor_bytes_per_pass": float(streamed)}
