"""Stability of the coupling in a dense bed: the kicked top layer of the demo bed.

The column runs of ``stability.py`` probe one grain; the coupling also fails collectively in a
dense bed (docs/coupling.md "Stability"). This case starts from the demo bed
(``configs/demo.toml``: d/Δx = 5, r = 2.5, Re_p = 1, θ = 0.67) at t = 54.5/Γ̇, the checkpoint
``tests/data/demo_bed_t54.5.chk.h5`` (its README says how it was made), gives the grains of
the top layer (4.0 < y < 5.4 d) a vertical velocity kick δ = 0.01 Γ̇d and steps the coupled
model with a fixed Δt, once with and once without the kick. With d_n the kicked minus the
unkicked mean vertical velocity of the layer after step n, divided by δ, the alternating part
a_n = |d_{n+1} − 2 d_n + d_{n−1}| / 4 measures the mode that grows in the unstable runs (the
layer oscillating in phase with period 2Δt).

A run is *stable* when it stays healthy for ``STEPS`` steps and the ringing decays: the mean of
a_n over the last 4 steps is below its mean over the first 4 (``decay`` < 1, also recorded).
Varied: the coupling scheme (the paper's forcing subloop; the virtual-mass stabilisation
C_v = 1; the subloop ended by a projection, ``subloop_projection``, with 2 and 3 subloops; the
converged forcing's forms, ``SCHEMES``) and Δt (the demo's dt_max = 0.01/Γ̇ and two halvings;
the instability does not shrink with Δt). "subloop projection, 3" is the bedload scene's
default (``BEDLOAD_SCHEME``). The code accepts every
one of these configurations (a run that goes unstable stops with a
message and keeps its last good checkpoint), so the expected value of every record is 1
(stable): an unstable record is a configuration the code lets a user run. The quick form runs
the bedload scene's scheme at Δt = 0.005 and 0.0025, ``CAPPED_SCHEME``'s and
``HYDRO_SCHEME``'s forms at 0.005.

``stability_refined_bed`` maps the same schemes and time steps at the paper's resolution
d/Δx = 10 (``refined_bed_run``): the bed of the checkpoint on the finer grid, its fluid
interpolated from the d/Δx = 5 field, stepped for 1/Γ̇; stable when the run stays healthy.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bedload import build_simulation, load_config
from bedload.coupling import BEDLOAD_SCHEME, CAPPED_HYDRO_SCHEME, CAPPED_SCHEME, HYDRO_SCHEME
from bedload.io.checkpoint import load_checkpoint
from bedload.scenes.refine import carry_coupled_state
from bedload.validation import Record, compare, validation_case

ROOT = Path(__file__).resolve().parents[4]
CHECKPOINT = ROOT / "tests" / "data" / "demo_bed_t54.5.chk.h5"
KICK = 1e-2
STEPS = 24
SCHEMES: dict[str, dict[str, Any]] = {
    "paper (2 subloops)": {"forcing_subloops": 2, "subloop_projection": False, "virtual_mass": 0.0},
    "virtual mass C_v=1": {"forcing_subloops": 2, "subloop_projection": False, "virtual_mass": 1.0},
    "subloop projection, 2": {"forcing_subloops": 2, "subloop_projection": True, "virtual_mass": 0.0},
    "subloop projection, 3": {"forcing_subloops": BEDLOAD_SCHEME.forcing_subloops,
                              "subloop_projection": BEDLOAD_SCHEME.subloop_projection,
                              "virtual_mass": BEDLOAD_SCHEME.virtual_mass},
    "subloop projection, 3, markers once per step": {
        "forcing_subloops": BEDLOAD_SCHEME.forcing_subloops,
        "subloop_projection": BEDLOAD_SCHEME.subloop_projection,
        "virtual_mass": BEDLOAD_SCHEME.virtual_mass, "markers_every_substep": False},
    "converged": {"forcing": "converged", "forcing_subloops": 1, "subloop_projection": False,
                  "virtual_mass": 0.0, "relaxation": 1.0},
    "converged, ω = 0.25": {"forcing": "converged", "forcing_subloops": 1,
                            "subloop_projection": False, "virtual_mass": 0.0, "relaxation": 0.25},
    "converged, α increment": {"forcing": "converged", "forcing_subloops": 1,
                               "subloop_projection": False, "virtual_mass": 0.0,
                               "relaxation": 1.0, "increment": "alpha"},
    "converged, full increment, enclosed fluid": {
        "forcing": "converged", "forcing_subloops": 1, "subloop_projection": False,
        "virtual_mass": 0.0, "relaxation": 1.0, "mass_source": "enclosed_fluid"},
    "converged, capped increment, enclosed fluid": {
        "forcing": "converged", "forcing_subloops": 1, "subloop_projection": False,
        "virtual_mass": 0.0, "relaxation": 1.0, "increment": CAPPED_SCHEME.increment,
        "mass_source": CAPPED_SCHEME.mass_source},
    "converged, full increment, enclosed fluid, hydrodynamic virtual mass": {
        "forcing": "converged", "forcing_subloops": 1, "subloop_projection": False,
        "virtual_mass": 0.0, "relaxation": 1.0, "increment": HYDRO_SCHEME.increment,
        "mass_source": HYDRO_SCHEME.mass_source,
        "hydro_virtual_mass": HYDRO_SCHEME.hydro_virtual_mass},
    "converged, capped increment, enclosed fluid, hydrodynamic virtual mass": {
        "forcing": "converged", "forcing_subloops": 1, "subloop_projection": False,
        "virtual_mass": 0.0, "relaxation": 1.0, "increment": CAPPED_HYDRO_SCHEME.increment,
        "mass_source": CAPPED_HYDRO_SCHEME.mass_source,
        "hydro_virtual_mass": CAPPED_HYDRO_SCHEME.hydro_virtual_mass},
}
"""The schemes compared; "subloop projection, 3" is the bedload scene's (``BEDLOAD_SCHEME``),
its "markers once per step" form the faster option of ``[ibm] markers_every_substep = false``
(decision 34), "converged" the forcing of docs/ibm.md "The converged forcing" with each
increment removing the whole slip (ω = 1) and a quarter of it, with eq. (3)'s α kept in the
increment (``increment = "alpha"``), and with the ``enclosed_fluid`` mass source, alone and with
the ``capped`` increment (``CAPPED_SCHEME``), and with the full increment, the enclosed fluid
and the hydrodynamic virtual mass (``HYDRO_SCHEME``), and the capped increment with it
(``CAPPED_HYDRO_SCHEME``)."""
TIME_STEPS = (0.01, 0.005, 0.0025)
QUICK = (("subloop projection, 3", 0.005), ("subloop projection, 3", 0.0025),
         ("converged, capped increment, enclosed fluid", 0.005),
         ("converged, full increment, enclosed fluid, hydrodynamic virtual mass", 0.005))
SOURCE = ("criterion: healthy and the kicked layer's alternating response decays over "
          f"{STEPS} steps (module docstring)")


def restore_demo_bed(sim: Any) -> None:
    """``sim.restore(CHECKPOINT)`` whatever the fluid scheme of ``sim``: the checkpoint's state
    (velocity, pressure, grains) is these runs' initial condition, not a run to go on with, so
    its scheme (``y``, the cost rule's at d/Δx = 5) need not be the one under test."""
    state = load_checkpoint(CHECKPOINT)["model"]
    if str(state["fluid"]["scheme"]) == sim.model.fluid.scheme:
        sim.restore(CHECKPOINT)
        return
    sim.model.load_state({**state, "fluid": {**state["fluid"], "scheme": sim.model.fluid.scheme}})


def kicked_layer_response(ibm: dict[str, Any], dt: float, steps: int = STEPS,
                          kick: float = KICK, viscous: str = "auto") -> tuple[np.ndarray, str | None]:
    """(a_n, problem) of the demo bed's top layer kicked vertically (module docstring), with
    the ``[ibm]`` settings ``ibm``, the fluid scheme ``viscous`` and a fixed Δt ``dt``;
    ``problem`` is the model's health message if a run went unhealthy (a_n then stops there)."""
    with tempfile.TemporaryDirectory() as scratch:
        config = load_config(ROOT / "configs" / "demo.toml").replace(
            run={"output": str(Path(scratch) / "unused.h5"), "checkpoint_interval": 0.0}, ibm=ibm,
            fluid={"viscous": viscous})
        sim = build_simulation(config)  # not prepared: the checkpoint replaces the initialisation
        histories = []
        for size in (0.0, kick):
            restore_demo_bed(sim)
            p = sim.model.dem.particles
            layer = (p.kind == 1) & (p.position[:, 1] > 4.0) & (p.position[:, 1] < 5.4)
            p.velocity[layer, 1] += size
            history = []
            for _ in range(steps):
                sim.model.time_step(dt)
                problem = sim.model.health()
                if problem is not None:
                    return np.array([]), problem
                history.append(p.velocity[layer, 1].mean())
            histories.append(np.array(history))
    d = (histories[1] - histories[0]) / kick
    return np.abs(d[2:] - 2.0 * d[1:-1] + d[:-2]) / 4.0, None


def kicked_verdict(alternating: np.ndarray, problem: str | None) -> tuple[bool, dict[str, Any]]:
    """(stable, record parameters) of a kicked-layer run: healthy and its ringing decays."""
    decay = ringing_decay(alternating) if problem is None else None
    return (decay is not None and decay < 1.0,
            {"decay": None if decay is None else round(decay, 4), "problem": problem or ""})


def ringing_decay(alternating: np.ndarray) -> float:
    """Mean alternating response of the last 4 steps over that of the first 4."""
    return float(alternating[-4:].mean() / alternating[:4].mean())


@validation_case(
    "stability_kicked_bed",
    title="Coupling stability of a dense bed: the kicked top layer of the demo bed",
    reference_source=SOURCE,
    tolerance_note="stable (1) expected for every configuration: the code accepts them all",
    topic="stability",
    quick={"runs": [list(run) for run in QUICK]},
    full={"runs": [[s, dt] for s in SCHEMES for dt in TIME_STEPS]},
)
def kicked_bed(form: Mapping[str, Any]) -> list[Record]:
    def kicked(scheme: str, dt: float) -> tuple[bool, dict[str, Any]]:
        return kicked_verdict(*kicked_layer_response(SCHEMES[scheme], dt))

    return _scheme_map("stability_kicked_bed", form["runs"], kicked, SOURCE, 5)


def _scheme_map(case: str, runs: Sequence[Sequence[Any]],
                run_one: Callable[[str, float], tuple[bool, dict[str, Any]]], source: str,
                resolution: int) -> list[Record]:
    """One record per (scheme, Δt) of ``runs``: value 1 when ``run_one(scheme, dt)`` reports a
    stable run, expected 1 (module docstring)."""
    records = []
    for scheme, dt in runs:
        start = time.perf_counter()
        stable, parameters = run_one(scheme, dt)
        records.append(compare(
            case, "stable", "range", 1.0 if stable else 0.0, [1.0, 1.0], None, source,
            resolution=resolution, wall_s=time.perf_counter() - start,
            parameters={"dt": dt, "scheme": scheme, **parameters},
        ))
    return records


# ---------------------------------------------------------------------- the bed at d/Δx = 10
REFINED_CELLS_PER_D = 10
REFINED_QUICK = (("subloop projection, 3", 0.005),)
REFINED_SOURCE = ("criterion: the demo bed carried to d/Δx = 10 stays healthy for 1/Γ̇ "
                  "(``refined_bed_run``)")


def refined_bed_run(ibm: dict[str, Any], dt: float, duration: float = 1.0,
                    viscous: str = "auto") -> tuple[str | None, int]:
    """(problem, steps run) of the demo bed at t = 54.5 carried to d/Δx = 10: the grains of the
    checkpoint, the fluid velocity interpolated trilinearly from its d/Δx = 5 field, the
    pressure zero, stepped for ``duration`` (1/Γ̇) with the fixed Δt ``dt`` and the ``[ibm]``
    settings ``ibm`` (the fluid scheme ``viscous``). The finer fluid adapts to the grains in the first steps: the transient
    that the paper's subloop does not survive (docs/coupling.md "Stability")."""
    state = load_checkpoint(CHECKPOINT)["model"]
    demo = load_config(ROOT / "configs" / "demo.toml")
    with tempfile.TemporaryDirectory() as scratch:
        config = demo.replace(run={"output": str(Path(scratch) / "unused.h5"), "checkpoint_interval": 0.0},
                              grid={"cells_per_d": REFINED_CELLS_PER_D}, ibm=ibm, fluid={"viscous": viscous})
        model = build_simulation(config).model  # not prepared: the checkpoint's bed replaces it
        carry_coupled_state(model, state)
        steps = int(round(duration / dt))
        for n in range(steps):
            model.time_step(dt)
            problem = model.health()
            if problem is not None:
                return problem, n + 1
    return None, steps


@validation_case(
    "stability_refined_bed",
    title="Coupling stability of a dense bed at d/Δx = 10: the demo bed carried to the finer grid",
    reference_source=REFINED_SOURCE,
    tolerance_note="stable (1) expected for every configuration: the code accepts them all",
    topic="stability",
    quick={"runs": [list(run) for run in REFINED_QUICK]},
    full={"runs": [[s, dt] for s in SCHEMES for dt in TIME_STEPS]},
)
def refined_bed(form: Mapping[str, Any]) -> list[Record]:
    def refined(scheme: str, dt: float) -> tuple[bool, dict[str, Any]]:
        problem, steps = refined_bed_run(SCHEMES[scheme], dt)
        return problem is None, {"steps": steps, "problem": problem or ""}

    return _scheme_map("stability_refined_bed", form["runs"], refined,
                       REFINED_SOURCE, REFINED_CELLS_PER_D)


# ---------------------------------------------------------------------- the released bed, longer
RELEASED_DT = 0.005
RELEASED_SOURCE = ("criterion: over 2/Γ̇ of the demo bed, the largest hydrodynamic load on a grain "
                   "grows by at most 1.5× from the first tenth of the steps to the last "
                   "(``released_bed_loads``)")
RELEASED_GROWTH = 1.5
"""Largest allowed growth of the largest load: a stable coupling's loads follow the flow, which
changes little over 2/Γ̇ of this bed; a slow instability or a windup of the carried force makes
them grow steadily (docs/ibm.md "The converged forcing"), which the 24 steps of the kicked bed
are too short to see."""


def released_verdict(largest: np.ndarray, problem: str | None, steps: int) -> tuple[bool, dict[str, Any]]:
    """(stable, record parameters) of a released-bed run: healthy and the largest load grows by
    at most ``RELEASED_GROWTH`` from the first tenth of the steps to the last."""
    tenth = max(1, steps // 10)
    growth = None if problem else float(largest[-tenth:].max() / largest[:tenth].max())
    return (growth is not None and growth <= RELEASED_GROWTH,
            {"growth": None if growth is None else round(growth, 3), "steps": steps, "problem": problem or ""})


def demo_bed_series(ibm: dict[str, Any], dt: float, steps: int,
                    measure: Callable[[Any], float], viscous: str = "auto",
                    dem: dict[str, Any] | None = None) -> tuple[np.ndarray, str | None]:
    """(``measure(model)`` after each step, problem) of the demo bed stepped from its checkpoint
    at t = 54.5 with a fixed Δt ``dt``, the ``[ibm]`` settings ``ibm``, the fluid scheme
    ``viscous`` and the ``[dem]`` settings ``dem`` (e.g. lubrication); the series stops at the
    first unhealthy step, ``problem`` its message."""
    with tempfile.TemporaryDirectory() as scratch:
        config = load_config(ROOT / "configs" / "demo.toml").replace(
            run={"output": str(Path(scratch) / "unused.h5"), "checkpoint_interval": 0.0}, ibm=ibm,
            fluid={"viscous": viscous}, dem=dem or {})
        sim = build_simulation(config)
        restore_demo_bed(sim)
        series = []
        for _ in range(steps):
            sim.model.time_step(dt)
            problem = sim.model.health()
            if problem is not None:
                return np.array(series), problem
            series.append(measure(sim.model))
    return np.array(series), None


def released_bed_loads(ibm: dict[str, Any], dt: float, steps: int,
                       viscous: str = "auto") -> tuple[np.ndarray, str | None]:
    """(largest |F_hydro| over the grains after each step, problem) of the demo bed stepped from
    its checkpoint (``demo_bed_series``)."""
    return demo_bed_series(ibm, dt, steps, lambda model: float(np.abs(model.loads.force).max()),
                           viscous)


@validation_case(
    "stability_released_bed",
    title="Coupling stability of a dense bed over 2/Γ̇: the growth of the largest grain load",
    reference_source=RELEASED_SOURCE,
    tolerance_note=f"growth <= {RELEASED_GROWTH:g} and healthy for every configuration",
    topic="stability",
    quick={"runs": [["subloop projection, 3", RELEASED_DT]], "steps": 40},
    full={"runs": [[s, RELEASED_DT] for s in SCHEMES], "steps": round(2.0 / RELEASED_DT)},
)
def released_bed(form: Mapping[str, Any]) -> list[Record]:
    def released(scheme: str, dt: float) -> tuple[bool, dict[str, Any]]:
        return released_verdict(*released_bed_loads(SCHEMES[scheme], dt, form["steps"]), form["steps"])

    return _scheme_map("stability_released_bed", form["runs"], released, RELEASED_SOURCE, 5)


# ---------------------------------------------------------------------- the viscous scheme
BEDLOAD = "subloop projection, 3"
CAPPED_HYDRO = "converged, capped increment, enclosed fluid, hydrodynamic virtual mass"
VISCOUS_RUNS = (*((bed, viscous, dt, BEDLOAD) for bed, viscous, dt in (
                    ("kicked", "factored", 0.04), ("kicked", "factored", 0.02),
                    ("kicked", "factored", 0.01), ("released", "factored", 0.04),
                    ("released", "factored", 0.02), ("released", "factored", 0.01),
                    ("released", "all", 0.02), ("released", "all", 0.01), ("released", "y", 0.01),
                    ("refined", "factored", 0.01), ("refined", "factored", 0.005),
                    ("refined", "factored", 0.0025))),
                *((bed, "factored", dt, CAPPED_HYDRO) for bed, dt in (
                    ("kicked", 0.04), ("kicked", 0.02), ("released", 0.04), ("released", 0.02),
                    ("refined", 0.01), ("refined", 0.005))))
"""(bed, fluid scheme, Δt, coupling scheme of ``SCHEMES``) of ``stability_viscous_scheme``. On the
demo bed (d/Δx = 5) Δt = 0.04 and 0.02 are the lid's CFL 1 and 0.5 limits, which the schemes
implicit in all directions (``factored``, ``all``) allow, and 0.01 the explicit x and z limit of
``y``, the scheme ``auto`` picks; on the refined bed (d/Δx = 10) 0.01, 0.005 and 0.0025 are the
same three limits. The bedload scene's coupling at each, and the converged forcing of
``CAPPED_HYDRO_SCHEME`` at the lid's limits."""
VISCOUS_SOURCE = ("criteria of the kicked, released and refined beds (stability_kicked_bed, "
                  "stability_released_bed, stability_refined_bed)")


def viscous_scheme_stable(bed: str, viscous: str, dt: float,
                          coupling: str = BEDLOAD) -> tuple[bool, dict[str, Any]]:
    """The coupling scheme ``coupling`` (a key of ``SCHEMES``) with the fluid scheme ``viscous``
    on ``bed`` at ``dt``, judged by that bed's own criterion."""
    scheme = SCHEMES[coupling]
    if bed == "kicked":
        return kicked_verdict(*kicked_layer_response(scheme, dt, viscous=viscous))
    if bed == "released":
        steps = round(2.0 / dt)
        return released_verdict(*released_bed_loads(scheme, dt, steps, viscous=viscous), steps)
    problem, steps = refined_bed_run(scheme, dt, viscous=viscous)
    return problem is None, {"steps": steps, "problem": problem or ""}


@validation_case(
    "stability_viscous_scheme",
    title="Coupling stability of a dense bed with each viscous scheme at the Δt it allows",
    reference_source=VISCOUS_SOURCE,
    tolerance_note="stable (1) expected for every configuration: the code accepts them all",
    topic="stability",
    quick={"runs": [["kicked", "factored", 0.01, BEDLOAD]]},
    full={"runs": [list(run) for run in VISCOUS_RUNS]},
)
def viscous_scheme_map(form: Mapping[str, Any]) -> list[Record]:
    records = []
    for bed, viscous, dt, coupling in form["runs"]:
        start = time.perf_counter()
        stable, parameters = viscous_scheme_stable(bed, viscous, dt, coupling)
        records.append(compare(
            "stability_viscous_scheme", "stable", "range", 1.0 if stable else 0.0, [1.0, 1.0], None,
            VISCOUS_SOURCE, resolution=REFINED_CELLS_PER_D if bed == "refined" else 5,
            wall_s=time.perf_counter() - start,
            parameters={"bed": bed, "viscous": viscous, "dt": dt, "scheme": coupling, **parameters}))
    return records
