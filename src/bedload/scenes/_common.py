"""Config sections and helpers shared by several scene kinds."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from bedload.coupling import (
    CONVERGED_RELAXATION,
    CONVERGED_RETRACTION,
    FORCING_SCHEMES,
    INCREMENTS,
    MASS_SOURCES,
    STRESSLET_INNER,
    CouplingParameters,
)
from bedload.schema import Key, Section

FORCING_KEYS = (
    Key("forcing", str, "subloops", "", "IBM forcing: 'subloops' (eq. 3 rebuilt from zero "
        "each substep; forcing_subloops, subloop_projection) or 'converged' (the force carried "
        "between substeps and corrected by one increment; docs/ibm.md)",
        choices=FORCING_SCHEMES),
    Key("relaxation", float, CONVERGED_RELAXATION, "", "ω of the converged forcing: the "
        "fraction of the slip one increment removes (docs/ibm.md)", low=0, open_low=True, high=1),
    Key("increment", str, "full", "", "increment of the converged forcing: 'full' (the whole "
        "slip at every forced node), 'alpha' (eq. 3's leading α kept; slow where α is small) or "
        "'capped' (min(1, α/0.25): slow only in the outer shell; docs/ibm.md)",
        choices=tuple(INCREMENTS)),
    Key("mass_source", str, "forced_cells", "", "cells of the converged forcing that keep the "
        "divergence the targets give them: 'forced_cells' (all six faces forced) or "
        "'enclosed_fluid' (every cell the forced faces cut off from the fluid, which then "
        "takes their sum back; stable in the dense bed with 'capped'; docs/ibm.md)",
        choices=MASS_SOURCES),
    Key("hydro_virtual_mass", float, 0.0, "", "C_h of the hydrodynamic virtual mass: the "
        "grains hold their hydrodynamic load relaxed with weight C_h/(r + C_h) towards the "
        "last substep's (docs/coupling.md \"Stability\"; 0 = off)", low=0),
    Key("stresslet_inner", str, "stress", "", "inner stress of the reported stresslet: "
        "'stress' (∫α σ dv, viscous part included: the volume form as derived) or 'pressure' "
        "(−∫α p dv I only: the rigid inside of the sharp limit; equals the flow's stresslet, "
        "docs/ibm.md \"The stresslet the flow carries\")", choices=STRESSLET_INNER),
    Key("radius_shift", float, 0.0, "Δx", "optional hydrodynamic-radius correction of the α "
        f"profile (0 = the paper's method; the converged forcing's validated retraction is "
        f"{-CONVERGED_RETRACTION:g}, docs/ibm.md)"),
)
"""The ``[ibm]`` keys choosing the forcing scheme, shared by every scene kind with an IBM."""

LUBRICATION_CUTOFF = Key(
    "lubrication_cutoff", float, 0.0, "Δx",
    "0: eq. (D1) for gaps <= R/2 (the paper); > 0: the resolved-gap correction below it "
    "(docs/ibm.md \"Lubrication\")", low=0)
"""δ_c of the lubrication force, in whichever section of a scene switches lubrication on."""

SECTION_FIELDS = {"transition_width": "thickness"}
"""``[ibm]`` keys whose ``CouplingParameters`` field has another name."""


def coupling_parameters(ibm: Mapping[str, Any], **fields: Any) -> CouplingParameters:
    """The coupling scheme of an ``[ibm]`` section: every key naming a field of
    ``CouplingParameters`` (or one of ``SECTION_FIELDS``), then ``fields`` (what a scene keeps
    in another section, e.g. the bedload scene's ``[dem] lubrication``)."""
    names = {f.name for f in dataclasses.fields(CouplingParameters)}
    chosen = {SECTION_FIELDS.get(key, key): value for key, value in ibm.items()
              if SECTION_FIELDS.get(key, key) in names}
    return CouplingParameters(**{**chosen, **fields})

RUN_SECTION = Section(
    "run",
    (
        Key("t_end", float, units="scene time unit", doc="simulated time to reach", low=0, open_low=True),
        Key("dt_max", float, 1.0, "scene time unit", "hard upper bound on the time step", low=0, open_low=True),
        Key("cfl", float, 0.5, "", "target advective CFL number of the adaptive time step", low=0, open_low=True, high=1.5),
        Key("seed", int, 12345, "", "random seed (initial packing, dispersion)", low=0),
        Key("threads", int, 0, "", "numba threads; 0 = all cores", low=0),
        Key("output", str, "runs/run.h5", "", "run file (HDF5) to write"),
        Key("snapshot_interval", float, 0.0, "scene time unit", "snapshot spacing; 0 = none", low=0),
        Key("series_interval", float, 0.0, "scene time unit", "time-series spacing; 0 = every step", low=0),
        Key("fields_interval", float, 0.0, "scene time unit", "3-D field output spacing (cell-centred velocity, pressure, α; an XDMF file for ParaView beside the run file; docs/hdf5.md); 0 = none", low=0),
        Key("checkpoint_interval", float, 0.0, "scene time unit", "checkpoint spacing; 0 = none", low=0),
        Key("keep_checkpoints", float, (), "scene time unit", "times at which a checkpoint is also kept as `<output>.t<T>.chk.h5`, never overwritten (the state another run starts from with `bedload run --start-from`)", low=0, length=-1),
    ),
    doc="How long to run and what to write.",
    required=True,
)


def apply_thread_count(run: Mapping[str, Any]) -> int:
    """Set numba's thread count from ``[run] threads`` (0 = every core numba sees); returns it.

    The count is process-wide in numba, so every scene's ``build`` calls this once.
    """
    import numba

    threads = int(run["threads"]) or numba.config.NUMBA_NUM_THREADS
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    return numba.get_num_threads()
