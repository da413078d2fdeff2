"""Progress of long work: one line every few seconds, in place on a terminal, as log lines otherwise.

``Progress`` is fed ``update(time, fields)`` after every step of a phase (the run itself, the
initialisation's settling and fixed-bed Couette phases) and decides itself when to show a line:
every ``interval`` seconds of wall time (2 s on a terminal, 30 s otherwise). The line carries
the phase, the simulated time against the phase's end, the fields given (Δt, CFL, q, ...),
the wall time per simulated time unit over the recent past and the ETA to the phase's end.

Output goes through the ``logging`` logger ``bedload.progress``; on a terminal the CLI's handler
redraws one line in place (``CliHandler``), elsewhere each update is one log record. Each record
also carries its numbers as ``record.progress`` (phase, time, end, rate), which a sweep's task
forwards to the sweep's summary table.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections import deque
from collections.abc import Callable, Mapping
from typing import TextIO

LOGGER = logging.getLogger("bedload.progress")

TERMINAL_INTERVAL_S = 2.0
LOG_INTERVAL_S = 30.0


def format_duration(seconds: float) -> str:
    """``1 h 02 min``, ``3 min 05 s`` or ``12 s``; ``?`` when not finite."""
    if not math.isfinite(seconds) or seconds < 0:
        return "?"
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours} h {minutes:02d} min"
    if minutes:
        return f"{minutes} min {secs:02d} s"
    return f"{secs} s"


class Progress:
    """Progress of one phase from ``start`` to ``end`` (simulated time).

    ``clock`` is the wall clock (``time.monotonic``; tests pass their own). The rate (wall
    seconds per simulated time unit) is measured over the last ``window`` updates that are at
    least a second apart, so the ETA follows the run's present speed, not its compile time.
    """

    def __init__(self, phase: str, start: float, end: float, unit: str = "1/Γ̇",
                 interval: float | None = None, clock: Callable[[], float] = time.monotonic,
                 logger: logging.Logger = LOGGER, window: int = 30, label: str = "t"):
        self.phase, self.start, self.end, self.unit = phase, float(start), float(end), unit
        self.label = label
        """What is counted: ``t`` (simulated time) or, e.g., ``cases done``."""
        self.interval = interval if interval is not None else default_interval()
        self.clock, self.logger = clock, logger
        now = clock()
        self._started = now
        self._last_shown = now
        self._history: deque[tuple[float, float]] = deque([(now, float(start))], maxlen=window)
        self.lines = 0

    def rate(self) -> float:
        """Wall seconds per simulated time unit over the recent updates (NaN before any)."""
        (w0, t0), (w1, t1) = self._history[0], self._history[-1]
        return (w1 - w0) / (t1 - t0) if t1 > t0 else math.nan

    def update(self, time_now: float,
               fields: Mapping[str, float] | Callable[[], Mapping[str, float]] | None = None,
               force: bool = False) -> bool:
        """Record the phase's simulated time; show a line if one is due (True if it showed).
        ``fields`` may be a callable: it is evaluated only when a line is shown."""
        now = self.clock()
        if now - self._history[-1][0] >= 1.0 or len(self._history) == 1:
            self._history.append((now, float(time_now)))
        if not force and now - self._last_shown < self.interval:
            return False
        self._last_shown = now
        values = fields() if callable(fields) else fields
        # the numbers behind the line, for handlers that show them otherwise (``bedload sweep``)
        numbers = {"phase": self.phase, "time": float(time_now), "end": self.end, "rate": self.rate()}
        self.logger.info(self.line(time_now, values or {}), extra={"progress": numbers})
        self.lines += 1
        return True

    def line(self, time_now: float, fields: Mapping[str, float]) -> str:
        rate = self.rate()
        remaining = max(self.end - time_now, 0.0)
        parts = [f"{self.phase}: {self.label} = {time_now:.4g}/{self.end:.4g}"]
        parts += [f"{name} {value:.3g}" for name, value in fields.items()]
        parts.append(f"{rate:.3g} s per {self.unit}" if math.isfinite(rate) else f"? s per {self.unit}")
        parts.append(f"ETA {format_duration(remaining * rate)}")
        return ", ".join(parts)

    def elapsed(self) -> float:
        return self.clock() - self._started


def default_interval() -> float:
    """2 s when stderr is a terminal, 30 s otherwise (a log file needs fewer lines)."""
    return TERMINAL_INTERVAL_S if sys.stderr.isatty() else LOG_INTERVAL_S


class CliHandler(logging.Handler):
    """The CLI's handler of every ``bedload`` record: on a terminal (``in_place``) a progress
    record is drawn over the previous one and any other record clears that line first; elsewhere
    every record is one timestamped line."""

    def __init__(self, stream: TextIO, in_place: bool):
        super().__init__()
        self.stream, self.in_place = stream, in_place
        self._open = False
        self.setFormatter(logging.Formatter("%(message)s" if in_place else "%(asctime)s %(message)s",
                                            "%H:%M:%S"))

    def emit(self, record: logging.LogRecord) -> None:
        text = self.format(record)
        if not self.in_place:
            self.stream.write(text + "\n")
        elif record.name == LOGGER.name:
            self.stream.write("\r\x1b[2K" + text)
            self._open = True
        else:
            self.stream.write(("\r\x1b[2K" if self._open else "") + text + "\n")
            self._open = False
        self.stream.flush()

    def end_line(self) -> None:
        """Leave the last progress line in place (at exit, before an error message)."""
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False

    def detach(self) -> None:
        """End the line and stop handling ``bedload`` records (the command is over)."""
        self.end_line()
        logging.getLogger("bedload").removeHandler(self)


def configure_cli_logging(stream: TextIO = sys.stderr) -> CliHandler:
    """Send the ``bedload`` loggers to ``stream`` through one ``CliHandler`` (in place on a
    terminal); returns it so that the CLI can end an open progress line."""
    root = logging.getLogger("bedload")
    root.setLevel(logging.INFO)
    root.propagate = False
    for handler in list(root.handlers):
        root.removeHandler(handler)
    handler = CliHandler(stream, in_place=stream.isatty())
    root.addHandler(handler)
    return handler
