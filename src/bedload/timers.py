"""Named timer scopes inside a time loop: where a step's wall time goes.

``Timers`` accumulates the wall time of each named scope (``with timers("forcing"): ...``);
the coupled loop times its pieces with it, and ``bedload bench coupled`` reads the totals, so
the breakdown comes from the loop itself rather than from wrappers put around its methods.
A scope costs about a microsecond, against tens of milliseconds per step.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager


class Timers:
    """Wall seconds per scope name since the last ``reset``."""

    def __init__(self) -> None:
        self.totals: defaultdict[str, float] = defaultdict(float)

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.totals[name] += time.perf_counter() - start

    def reset(self) -> None:
        self.totals.clear()
