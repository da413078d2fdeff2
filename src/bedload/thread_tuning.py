"""Choosing the thread count while a run goes on, from the run's own step times.

On a machine shared with other work, a parallel step is only as fast as its slowest thread: a
second thread on a core another process holds makes the step slower than one thread would
(``bedload bench threading``). The load of a shared machine changes during a long run, so no
count chosen at the start stays right. ``ThreadTuner`` therefore measures: it times ``window``
steps at the current count, then ``window`` steps at the other candidate, keeps the faster
(the current one unless the other is faster by ``margin``), and probes again ``period_s``
wall seconds later. The compiled kernels give the same bits for any thread count (each
particle and each grid line is summed by one thread; tests/simulation/test_thread_tuning.py runs a coupled
scene switching every step against one thread), so tuning changes the speed of a run, never
its result.
"""

from __future__ import annotations

import logging
import statistics
import time
from collections.abc import Callable

LOGGER = logging.getLogger(__name__)


class ThreadTuner:
    """Keeps the faster of ``candidates`` thread counts, re-measured every ``period_s``.

    ``step_done(seconds)`` is called after every step with its wall time. ``set_threads`` and
    ``clock`` default to numba's and ``time.monotonic``; tests pass their own.
    """

    def __init__(self, candidates: tuple[int, ...], window: int = 8, period_s: float = 60.0,
                 margin: float = 0.05, set_threads: Callable[[int], None] | None = None,
                 clock: Callable[[], float] = time.monotonic):
        if len(candidates) < 2:
            raise ValueError("a thread tuner needs at least two candidate counts")
        self.candidates = tuple(candidates)
        self.window, self.period_s, self.margin = int(window), float(period_s), float(margin)
        self._set = set_threads or _numba_set_threads
        self.clock = clock
        self.current = self.candidates[0]
        self._trial: int | None = None
        self._times: list[float] = []
        self._reference = float("inf")
        self._next_probe = clock()
        self.switches = 0
        self._set(self.current)

    def step_done(self, seconds: float) -> None:
        """Record one step's wall time; start, continue or finish a comparison."""
        if self._trial is None and self.clock() < self._next_probe:
            return
        self._times.append(seconds)
        if len(self._times) < self.window:
            return
        median = statistics.median(self._times)
        self._times = []
        if self._trial is None:            # the current count's window is done: try the next
            self._reference = median
            self._trial = self._other()
            self._set(self._trial)
            return
        if median < self._reference * (1.0 - self.margin):
            LOGGER.info(f"threads: {self._trial} instead of {self.current} "
                        f"({1e3 * median:.3g} ms against {1e3 * self._reference:.3g} ms per step)")
            self.current = self._trial
            self.switches += 1
        self._set(self.current)
        self._trial = None
        self._next_probe = self.clock() + self.period_s

    def _other(self) -> int:
        i = self.candidates.index(self.current)
        return self.candidates[(i + 1) % len(self.candidates)]


def _numba_set_threads(count: int) -> None:
    import numba

    numba.set_num_threads(count)


def default_tuner(requested: int) -> ThreadTuner | None:
    """A tuner between every core and one thread when ``[run] threads`` is 0 (automatic) and
    numba has more than one thread; None when the user fixed the count."""
    import numba

    most = int(numba.config.NUMBA_NUM_THREADS)
    if requested != 0 or most < 2:
        return None
    return ThreadTuner((most, 1))
