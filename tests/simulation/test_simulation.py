"""The generic run loop with a toy model: schedules, stop time, blow-up, exact restart."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedload.errors import SimulationBlowup
from bedload.io.checkpoint import load_checkpoint
from bedload.simulation import Schedule, Simulation


class Toy:
    """x' = −x + noise, with a state-dependent stable Δt; the state turns NaN after ``blowup``."""

    def __init__(self, blowup: float = math.inf, seed: int = 1):
        self.time = 0.0
        self.iteration = 0
        self.x = np.linspace(1.0, 2.0, 4)
        self.blowup = blowup
        self.rng = np.random.default_rng(seed)

    def time_step(self, dt: float) -> None:
        self.x = self.x * math.exp(-dt) + 1e-3 * self.rng.standard_normal(self.x.shape)
        if self.time > self.blowup:
            self.x[1] = math.nan
        self.time += dt
        self.iteration += 1

    def stable_dt(self) -> float:
        return 0.3 / (1.0 + float(np.abs(self.x).max()))

    def health(self) -> str | None:
        return None if np.isfinite(self.x).all() else "x is not finite"

    def state(self) -> dict:
        return {"x": self.x.copy(), "rng": self.rng.bit_generator.state}

    def load_state(self, state: dict) -> None:
        self.x = state["x"].copy()
        self.rng.bit_generator.state = state["rng"]

    def diagnostics(self) -> dict:
        return {"x_max": float(self.x.max())}


def record_times(sim: Simulation, name: str, schedule: Schedule) -> list[float]:
    fired: list[float] = []
    sim.add_callback(name, schedule, lambda s: fired.append(s.model.time))
    return fired


def test_callbacks_fire_on_schedule_and_stop_time_is_hit():
    sim = Simulation(Toy(), stop_time=1.05, dt_max=0.1)
    steps = record_times(sim, "every_step", Schedule(every=1))
    quarter = record_times(sim, "quarter", Schedule(interval=0.25))
    third = record_times(sim, "every_3", Schedule(every=3))
    sim.run()
    assert sim.model.time == pytest.approx(1.05, rel=1e-14)
    assert steps[0] == 0.0 and steps[-1] == sim.model.time
    assert all(b > a for a, b in zip(steps, steps[1:], strict=False))
    assert max(np.diff(steps)) <= 0.1 + 1e-15
    # an interval schedule fires at the first step at or after each multiple of its interval
    expected = [min(t for t in steps if t >= k * 0.25 - 1e-12) for k in range(5)]
    assert quarter == expected
    assert third == steps[::3]


def test_steps_land_on_the_times_of_landing_schedules_in_equal_steps():
    sim = Simulation(Toy(), stop_time=1.05, dt_max=0.07)
    steps = record_times(sim, "every_step", Schedule(every=1))
    landed = record_times(sim, "landed", Schedule(interval=0.25, land=True))
    after = record_times(sim, "after", Schedule(interval=0.1))
    sim.run()
    np.testing.assert_allclose(landed, [0.0, 0.25, 0.5, 0.75, 1.0], rtol=0, atol=1e-14)
    dt = np.diff(steps)
    assert dt.max() <= 0.07 * (1 + 1e-9)
    # between two landing times every step is as long as the others: no remnant step
    for lo, hi in zip([0.0, *landed[1:]], [*landed[1:], 1.05], strict=True):
        inside = dt[(np.array(steps[:-1]) >= lo - 1e-12) & (np.array(steps[1:]) <= hi + 1e-12)]
        assert inside.max() - inside.min() < 1e-12 and len(inside) == math.ceil((hi - lo) / 0.07 - 1e-9)
    # a schedule that does not land fires at the first step at or after its times
    assert after == [min(t for t in steps if t >= k * 0.1 - 1e-12) for k in range(11)]


def blown_up(model, path, match: str) -> tuple[Simulation, dict]:
    """Run ``model`` to its blow-up (the message matching ``match``), checkpointing to ``path``
    every 0.2; the simulation and the checkpoint it kept, which the message names."""
    sim = Simulation(model, stop_time=10.0, dt_max=0.05, checkpoint_path=path,
                     checkpoint_interval=0.2)
    with pytest.raises(SimulationBlowup, match=match) as info:
        sim.run()
    assert str(path) in str(info.value)
    return sim, load_checkpoint(path)


def test_blowup_raises_and_keeps_the_last_good_checkpoint(tmp_path):
    path = tmp_path / "ck.h5"
    sim, state = blown_up(Toy(blowup=0.7), path, "x is not finite")
    assert sim.last_good_checkpoint == path
    assert np.isfinite(state["model"]["x"]).all()
    assert state["simulation"]["time"] < sim.model.time


class Collapsing(Toy):
    """A toy whose stable Δt shrinks by 10 every step after ``collapse``, its state still
    finite: the adaptive step would go to zero without the run ever failing."""

    def __init__(self, collapse: float):
        super().__init__()
        self.collapse, self.limit = collapse, 0.05

    def time_step(self, dt: float) -> None:
        super().time_step(dt)
        if self.time > self.collapse:
            self.limit /= 10.0

    def stable_dt(self) -> float:
        return self.limit


def test_a_collapsing_time_step_stops_the_run_and_keeps_the_last_good_checkpoint(tmp_path):
    sim, state = blown_up(Collapsing(collapse=0.5), tmp_path / "ck.h5", "time step collapsed")
    assert state["simulation"]["time"] == pytest.approx(0.4)
    assert sim.model.time < 0.6


def test_a_step_growing_from_far_below_dt_max_is_not_a_collapse():
    """A start-up ramp: the first steps are 10⁻⁶ of dt_max and grow tenfold per step."""
    model = Collapsing(collapse=math.inf)
    model.limit = 1e-6
    grow = Collapsing.time_step

    def time_step(dt: float) -> None:
        grow(model, dt)
        model.limit = min(0.05, model.limit * 10.0)

    model.time_step = time_step
    sim = Simulation(model, stop_time=1.0, dt_max=1.0)
    sim.run()
    assert sim.model.time == pytest.approx(1.0)


def test_restart_is_bit_for_bit(tmp_path):
    def simulation(checkpoint=None, interval=None):
        sim = Simulation(Toy(seed=5), stop_time=2.0, dt_max=0.07, checkpoint_path=checkpoint,
                         checkpoint_interval=interval)
        # "quarter" fires at the same steps as the checkpoint: a resumed run must neither
        # repeat nor skip those outputs
        fired = {"output": record_times(sim, "output", Schedule(interval=0.3)),
                 "quarter": record_times(sim, "quarter", Schedule(interval=0.25)),
                 "landed": record_times(sim, "landed", Schedule(interval=0.4, land=True))}
        return sim, fired

    # the same checkpoint schedule as the interrupted run: steps land on checkpoint times
    whole, fired_whole = simulation(tmp_path / "whole.h5", 0.5)
    whole.run()

    # a run stopped (as if killed) some steps after its last periodic checkpoint
    path = tmp_path / "half.h5"
    first, _ = simulation(path, 0.5)
    first.max_iterations = 20
    first.run()
    ck = load_checkpoint(path)
    assert 0.5 < ck["simulation"]["time"] < first.model.time

    second, fired_second = simulation(tmp_path / "second.h5", 0.5)
    second.run(resume=path)
    assert second.model.time == whole.model.time
    assert second.model.iteration == whole.model.iteration
    assert second.model.x.tobytes() == whole.model.x.tobytes()
    for name, times in fired_whole.items():
        assert fired_second[name] == [t for t in times if t > ck["simulation"]["time"]], name


def test_kept_checkpoints_are_written_once_each_and_not_again_after_a_resume(tmp_path):
    def kept(t):
        return tmp_path / f"kept{t:g}.h5"

    sim = Simulation(Toy(), stop_time=0.6, dt_max=0.1, checkpoint_path=tmp_path / "roll.h5",
                     checkpoint_interval=0.25)
    sim.keep_checkpoints([0.0, 0.35, 0.5], kept)
    sim.run()
    written = {t: float(load_checkpoint(kept(t))["simulation"]["time"]) for t in (0.0, 0.35, 0.5)}
    assert written[0.0] == 0.0
    # steps land on the kept times
    assert written[0.35] == pytest.approx(0.35, abs=1e-12) and written[0.5] == pytest.approx(0.5)
    stamps = {t: kept(t).stat().st_mtime_ns for t in (0.0, 0.35)}
    resumed = Simulation(Toy(), stop_time=0.9, dt_max=0.1)
    resumed.keep_checkpoints([0.0, 0.35, 0.5, 0.75], kept)
    resumed.run(resume=kept(0.35))  # the times before are not written again
    assert {t: kept(t).stat().st_mtime_ns for t in stamps} == stamps
    assert float(load_checkpoint(kept(0.5))["simulation"]["time"]) == pytest.approx(0.5)
    assert float(load_checkpoint(kept(0.75))["simulation"]["time"]) == pytest.approx(0.75, abs=1e-12)
