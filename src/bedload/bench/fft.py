"""``bedload bench fft``: the FFT library choice of the Poisson solver (docs/fluid.md).

Forward and inverse real transforms over x and z of a (40, 200, 40) array (the reference box),
the work of the periodic axes in every pressure solve: ``scipy.fft`` with one and two workers
(fresh outputs; the inverse copies its input, as the solver must, since scipy may overwrite
it), ``numpy.fft`` with fresh outputs and with ``out=`` buffers owned by the caller (what
``bedload.fluid.direct`` uses). Medians of 30 calls after a warm-up.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from bedload.bench import bench_scene, median_time

SHAPE = (40, 200, 40)
AXES = (0, 2)


def _variants(field: np.ndarray) -> dict[str, tuple[int, Callable[[], Any], Callable[[], Any]]]:
    """label → (threads, forward call, inverse call)."""
    import scipy.fft

    spectrum = np.fft.rfftn(field, axes=AXES)
    forward_out = np.empty_like(spectrum)
    inverse_out = np.empty_like(field)
    lengths = [SHAPE[a] for a in AXES]

    def scipy_pair(workers: int) -> tuple[int, Callable[[], Any], Callable[[], Any]]:
        return (workers, lambda: scipy.fft.rfftn(field, axes=AXES, workers=workers),
                lambda: scipy.fft.irfftn(spectrum.copy(), s=lengths, axes=AXES, workers=workers))

    return {
        "scipy.fft, workers = 1, fresh outputs": scipy_pair(1),
        "scipy.fft, workers = 2, fresh outputs": scipy_pair(2),
        "numpy.fft, fresh outputs": (1, lambda: np.fft.rfftn(field, axes=AXES),
                                     lambda: np.fft.irfftn(spectrum, s=lengths, axes=AXES)),
        "numpy.fft, out= buffers (used)": (
            1, lambda: np.fft.rfftn(field, axes=AXES, out=forward_out),
            lambda: np.fft.irfftn(spectrum, s=lengths, axes=AXES, out=inverse_out)),
    }


@bench_scene("fft")
def run(quick: bool) -> list[dict[str, Any]]:
    repeats = 3 if quick else 30
    field = np.random.default_rng(0).standard_normal(SHAPE)
    out = []
    for label, (threads, forward, inverse) in _variants(field).items():
        forward_s, _ = median_time(forward, repeats)
        inverse_s, _ = median_time(inverse, repeats)
        out.append({"label": label, "cells": int(np.prod(SHAPE)), "threads": threads,
                    "forward_ms": 1e3 * forward_s, "inverse_ms": 1e3 * inverse_s})
    return out
