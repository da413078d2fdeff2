"""``bedload.thread_tuning``: the tuner keeps the faster thread count, and switching counts
while a coupled run goes on changes no bit of its result."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from bedload import build_simulation, load_config
from bedload.scenes.bedload_couette import tiny_case
from bedload.thread_tuning import ThreadTuner


class Machine:
    """Step times that depend on the thread count; a clock that the steps advance."""

    def __init__(self, cost: dict[int, float]):
        self.cost, self.now, self.threads, self.history = cost, 0.0, None, []

    def set_threads(self, n: int) -> None:
        self.threads = n
        self.history.append(n)

    def clock(self) -> float:
        return self.now

    def run(self, tuner: ThreadTuner, steps: int) -> None:
        for _ in range(steps):
            seconds = self.cost[self.threads]
            self.now += seconds
            tuner.step_done(seconds)


@pytest.mark.parametrize("cost, expected", [({2: 0.2, 1: 0.1}, 1), ({2: 0.06, 1: 0.1}, 2)])
def test_tuner_settles_on_the_faster_count(cost, expected):
    machine = Machine(cost)
    tuner = ThreadTuner((2, 1), window=4, period_s=10.0, set_threads=machine.set_threads,
                        clock=machine.clock)
    machine.run(tuner, 200)
    assert tuner.current == expected and machine.threads == expected
    # one probe per period, each of one window: most steps run at the chosen count
    assert machine.history.count(3 - expected) <= 1 + 200 * max(cost.values()) / 10.0


def test_tuner_follows_a_machine_that_gets_busy_and_quiet_again():
    machine = Machine({2: 0.05, 1: 0.08})
    tuner = ThreadTuner((2, 1), window=4, period_s=1.0, set_threads=machine.set_threads,
                        clock=machine.clock)
    machine.run(tuner, 100)
    assert tuner.current == 2
    machine.cost = {2: 0.3, 1: 0.09}      # another process takes a core
    machine.run(tuner, 100)
    assert tuner.current == 1
    machine.cost = {2: 0.05, 1: 0.08}     # it ends
    machine.run(tuner, 200)
    assert tuner.current == 2 and tuner.switches == 2


def test_a_small_difference_does_not_switch():
    machine = Machine({2: 0.100, 1: 0.098})
    tuner = ThreadTuner((2, 1), window=4, period_s=0.5, margin=0.05,
                        set_threads=machine.set_threads, clock=machine.clock)
    machine.run(tuner, 100)
    assert tuner.current == 2 and tuner.switches == 0


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
def test_switching_threads_every_step_changes_no_bit(tmp_path):
    results = {}
    for label, threads in (("one", 1), ("switching", 0)):
        path = tmp_path / f"{label}.toml"
        path.write_text(tiny_case(run={"t_end": 1.0, "output": str(tmp_path / f"{label}.h5"),
                                       "series_interval": 0.05, "threads": threads},
                                  init={"couette_max_time": 0.5}))
        sim = build_simulation(load_config(path))
        if threads == 0:
            sim.thread_tuner = ThreadTuner((2, 1), window=1, period_s=0.0)
        sim.run()
        p = sim.model.dem.particles
        results[label] = (p.position.copy(), p.velocity.copy(),
                          [a.copy() for a in sim.model.fluid.velocity])
        if threads == 0:
            assert sim.model.iteration > 12
    one, switching = results["one"], results["switching"]
    np.testing.assert_array_equal(switching[0], one[0])
    np.testing.assert_array_equal(switching[1], one[1])
    for a, b in zip(switching[2], one[2], strict=False):
        np.testing.assert_array_equal(a, b)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
