"""Progress lines of long work (``bedload.progress``): when they appear, what they say."""

import io
import logging

import pytest

from bedload.progress import CliHandler, Progress, format_duration


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def recording_logger(name):
    logger = logging.getLogger(name)
    logger.propagate = False
    logger.handlers.clear()
    logger.setLevel(logging.INFO)
    records = []

    class Keep(logging.Handler):
        def emit(self, record):
            records.append(record.getMessage())

    logger.addHandler(Keep())
    return logger, records


def test_lines_appear_once_per_interval_with_rate_and_eta():
    clock = FakeClock()
    logger, lines = recording_logger("test.progress.interval")
    progress = Progress("run", 0.0, 100.0, unit="1/Γ̇", interval=5.0, clock=clock, logger=logger)
    shown = []
    for step in range(1, 21):          # 2 wall seconds per simulated unit, 1 unit per step
        clock.now += 2.0
        shown.append(progress.update(float(step), {"q": 0.5}))
    # a line when 5 s have passed since the last one: every third step (6 s)
    assert sum(shown) == len(lines) == 6
    last = lines[-1]
    assert last.startswith("run: t = 18/100")
    assert "q 0.5" in last and "2 s per 1/Γ̇" in last
    assert "ETA 2 min 44 s" in last      # 82 units left at 2 s each


def test_fields_callable_is_evaluated_only_when_a_line_is_shown():
    clock = FakeClock()
    logger, lines = recording_logger("test.progress.lazy")
    calls = []

    def fields():
        calls.append(1)
        return {"CFL": 0.4}

    progress = Progress("run", 0.0, 10.0, interval=10.0, clock=clock, logger=logger)
    for step in range(5):
        clock.now += 1.0
        progress.update(float(step), fields)
    assert calls == [] and lines == []
    progress.update(5.0, fields, force=True)
    assert len(calls) == 1 and "CFL 0.4" in lines[0]


@pytest.mark.parametrize("seconds, text", [(12.4, "12 s"), (185, "3 min 05 s"),
                                           (3720, "1 h 02 min"), (float("nan"), "?")])
def test_durations_read_as_a_person_would_say_them(seconds, text):
    assert format_duration(seconds) == text


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_terminal_draws_progress_in_place_and_other_lines_below():
    stream = Tty()
    handler = CliHandler(stream, in_place=True)
    logger = logging.getLogger("bedload.progress")
    other = logging.getLogger("bedload.somewhere")
    for lg in (logger, other):
        lg.handlers.clear()
        lg.propagate = False
        lg.setLevel(logging.INFO)
        lg.addHandler(handler)
    try:
        logger.info("run: t = 1")
        logger.info("run: t = 2")
        other.info("phase done")
        handler.end_line()
    finally:
        for lg in (logger, other):
            lg.handlers.clear()
            lg.propagate = True
    text = stream.getvalue()
    assert text == "\r\x1b[2Krun: t = 1\r\x1b[2Krun: t = 2\r\x1b[2Kphase done\n"


def test_log_lines_are_timestamped_when_not_a_terminal():
    stream = io.StringIO()
    handler = CliHandler(stream, in_place=False)
    record = logging.LogRecord("bedload.progress", logging.INFO, __file__, 1, "run: t = 1", None, None)
    handler.emit(record)
    line = stream.getvalue()
    assert line.endswith(" run: t = 1\n") and line[2] == ":" and line[5] == ":"
