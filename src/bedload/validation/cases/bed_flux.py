"""Δt independence of the demo bed's grain flux: the bed-scale test of a Δt-converged forcing.

The fixed-array and single-sphere cases test the forcing grain by grain; what a user reads off a
bedload run is the bed's grain flux. From the demo bed at t = 54.5/Γ̇ (the checkpoint of
``stability_bed``: d/Δx = 5, r = 2.5, Re_p = 1, θ = 0.67, 85 grains) each coupling scheme
steps the bed with a fixed Δt for ``duration``/Γ̇, with the viscous terms implicit in all three
directions (``factored``: the one fluid scheme stable at every Δt compared, so that only the
coupling's Δt changes), recording the grain flux q (``CoupledModel.grain_flux``, d²Γ̇) after
every step. Per scheme, the mean of q at each larger Δt is compared with its mean at the
smallest Δt (a self-convergence reference: the same scheme, the same start).

Tolerance: relative ``TOLERANCE``, fixed before the case's runs at twice the 95 % half-width
(about 10 %) of the mean of q over 50/Γ̇ of this bed, measured on probe runs of the demo
config (docs/notes/2026-12-21-converged-reproduction.md): two runs of one converged scheme
differ by about that much from chaos alone, while a coupling whose grains feel a resistance
growing as 1/Δt (the forcing rebuilt from zero each substep, docs/ibm.md) moves the flux by
more. Each record's parameters carry both runs' 95 % intervals (``flux_plateau``: block means
over the run). The schemes: the bedload scene's (``BEDLOAD_SCHEME``) and the converged forcing
that ran the reproduction (``CAPPED_HYDRO_SCHEME``; ``stability_bed.SCHEMES``).

``bedload_flux_time_step_lubricated`` repeats it for ``CAPPED_HYDRO_SCHEME`` with the
resolved-gap lubrication below δ_c = Δx (``[dem] lubrication = true, lubrication_cutoff = 1``;
docs/ibm.md "Lubrication"), the film the grid does not resolve.
``bedload_flux_time_step_markers_once`` repeats it for ``CAPPED_HYDRO_SCHEME`` with the markers
placed once per fluid step (``[ibm] markers_every_substep = false``), the cheaper placement.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from bedload.reproduction.pipeline import flux_plateau
from bedload.validation import Record, compare, validation_case
from bedload.validation.cases.stability_bed import BEDLOAD, CAPPED_HYDRO, SCHEMES, demo_bed_series

CASE = "bedload_flux_time_step"
LUBRICATED_CASE = "bedload_flux_time_step_lubricated"
MARKERS_ONCE_CASE = "bedload_flux_time_step_markers_once"
MARKERS_ONCE = {"markers_every_substep": False}
"""The ``[ibm]`` setting of the markers-once case, on top of the scheme's."""
LUBRICATION = {"lubrication": True, "lubrication_cutoff": 1.0}
"""The ``[dem]`` settings of the lubricated case: the resolved-gap form below one cell."""
TOLERANCE = 0.2
TOLERANCE_NOTE = (f"relative {TOLERANCE:g} (twice the 95 % half-width of one run's mean flux "
                  "over 50/Γ̇, module docstring), fixed before the runs")
START = 54.5
"""t (1/Γ̇) of the demo bed's checkpoint, where every run starts."""
VISCOUS = "factored"
SOURCE = "the same scheme from the same bed at the smallest Δt (a self-convergence reference)"
TIME_STEPS = (0.005, 0.01, 0.02)
LABELS = {BEDLOAD: "bedload scheme", CAPPED_HYDRO: "CAPPED_HYDRO_SCHEME"}
"""How a record's quantity names its scheme."""


def bed_flux(scheme: str, dt: float, duration: float, dem: dict[str, Any] | None = None,
             ibm: dict[str, Any] | None = None) -> dict[str, Any]:
    """Mean grain flux of the demo bed stepped with ``scheme`` (a key of ``SCHEMES``; ``ibm``
    overrides some of its ``[ibm]`` settings) and the ``[dem]`` settings ``dem`` at the fixed
    ``dt`` for ``duration``/Γ̇ from its checkpoint, with its 95 % interval; ``problem`` if the
    run went unhealthy (the mean is then over the steps before it)."""
    steps = round(duration / dt)
    q, problem = demo_bed_series(SCHEMES[scheme] | (ibm or {}), dt, steps,
                                 lambda model: model.grain_flux(), viscous=VISCOUS, dem=dem)
    if q.size < 4:
        return {"q_mean": float("nan"), "q_ci_low": float("nan"), "q_ci_high": float("nan"),
                "problem": problem or ""}
    t = START + dt * np.arange(1, q.size + 1)
    plateau = flux_plateau(t, q, (float(t[0]), float(t[-1])))
    return {key: plateau[key] for key in ("q_mean", "q_ci_low", "q_ci_high")} | {
        "problem": problem or ""}


@validation_case(
    CASE,
    title="Grain flux of the demo bed against Δt: each coupling scheme against itself at the "
    "smallest Δt",
    reference_source=SOURCE,
    tolerance_note=TOLERANCE_NOTE,
    topic="coupling",
    quick={"schemes": [BEDLOAD, CAPPED_HYDRO], "time_steps": [0.01, 0.02], "duration": 2.0},
    full={"schemes": [BEDLOAD, CAPPED_HYDRO], "time_steps": list(TIME_STEPS), "duration": 50.0},
)
def flux_time_step(form: Mapping[str, Any]) -> list[Record]:
    return flux_records(CASE, form)


def register_converged_variant(case: str, what: str, quick_duration: float,
                               **settings: dict[str, Any]) -> None:
    """Register ``case``: the flux case for ``CAPPED_HYDRO_SCHEME`` alone with ``settings``
    (``dem``: ``[dem]`` settings; ``ibm``: overrides of the scheme's ``[ibm]`` ones), ``what``
    saying what differs."""
    validation_case(
        case,
        title=f"Grain flux of the demo bed against Δt {what}: the converged forcing against "
        "itself at the smallest Δt",
        reference_source=SOURCE,
        tolerance_note=TOLERANCE_NOTE,
        topic="coupling",
        quick={"schemes": [CAPPED_HYDRO], "time_steps": [0.01, 0.02],
               "duration": quick_duration, **settings},
        full={"schemes": [CAPPED_HYDRO], "time_steps": list(TIME_STEPS), "duration": 50.0,
              **settings},
    )(lambda form: flux_records(case, form))


register_converged_variant(LUBRICATED_CASE, "with the resolved-gap lubrication", 1.0,
                           dem=LUBRICATION)
register_converged_variant(MARKERS_ONCE_CASE, "with the markers placed once per fluid step", 2.0,
                           ibm=MARKERS_ONCE)


def flux_records(case: str, form: Mapping[str, Any]) -> list[Record]:
    """Per scheme of ``form``, each larger Δt's mean flux against the smallest Δt's."""
    records = []
    dem, ibm = form.get("dem"), form.get("ibm")
    for scheme in form["schemes"]:
        smallest, *others = sorted(form["time_steps"])
        reference = bed_flux(scheme, smallest, form["duration"], dem, ibm)
        for dt in others:
            start = time.perf_counter()
            measured = bed_flux(scheme, dt, form["duration"], dem, ibm)
            records.append(compare(
                case, f"mean grain flux q/(d²Γ̇) at Δt = {dt:g} over {form['duration']:g}/Γ̇, "
                f"{LABELS[scheme]}", "relative", measured["q_mean"], reference["q_mean"],
                TOLERANCE, SOURCE, resolution=5, wall_s=time.perf_counter() - start,
                parameters={"scheme": scheme, "dt": dt, "dt_reference": smallest,
                            "viscous": VISCOUS, "duration": form["duration"], "dem": dem or {},
                            "ibm": ibm or {},
                            **{k: v for k, v in measured.items() if k != "q_mean"},
                            **{f"reference_{k}": v for k, v in reference.items()}}))
    return records
