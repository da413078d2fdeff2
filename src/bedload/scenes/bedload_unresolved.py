"""Scene kind ``bedload_unresolved``: rung 1 of the fidelity ladder, unresolved Euler–Lagrange.

The resolved scene's cell, grains and DEM (``bedload_couette``: the same bed, settled and
released the same way) in an x–z-averaged 1-D fluid column coupled by the paper's
Richardson–Zaki drag (App. C; ``bedload.unresolved``, docs/unresolved.md). A
``bedload_couette`` config runs unchanged with its kind switched: the same ``[run]``,
``[physics]``/``[dimensional]``, ``[geometry]``, ``[particles]``, ``[grid]`` (the column's cell
height Δy = d/cells_per_d), ``[dem]`` and ``[init]`` keys; ``[fluid]`` and ``[ibm]`` are
accepted and unused (no 3-D fluid solver, no immersed boundary at this rung); ``[unresolved]``
holds this rung's own keys. Run files have the resolved layout, so ``bedload upscale`` reads
them. Units: d, 1/Γ̇, ρ_f.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from bedload.errors import ConfigError
from bedload.io.paths import checkpointing
from bedload.rheology.laws import beta_from_re_theta
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import RUN_SECTION, apply_thread_count
from bedload.scenes.bedload_couette import (
    DEM,
    DIMENSIONAL,
    FLUID,
    GEOMETRY,
    GRID,
    IBM,
    INIT,
    PARTICLES,
    PHYSICS,
    RANDOM_CLOSE_PACKING,
    attach_run_file,
    bed_top,
    check_bed,
    check_whole_cells,
    derive_bed,
    dimensional_scales,
    hold_until_steady_then_release,
    linear_start_profile,
    loose_bed,
    settle_dry,
)
from bedload.scenes.bedload_couette import DERIVED_DOC as RESOLVED_DERIVED_DOC
from bedload.schema import Key, Section
from bedload.simulation import Simulation
from bedload.unresolved.column import FluidColumn
from bedload.unresolved.drag import PAPER_EXPONENT, DragLaw
from bedload.unresolved.model import UnresolvedModel

if TYPE_CHECKING:
    from bedload.config import Config

FLUID_VISCOSITIES = ("eq32", "clear")

UNRESOLVED = Section(
    "unresolved",
    (
        Key("kernel_width", float, 1.0, "d", "h_g of the Gaussian of eq. (11) smoothing φ and the "
            "grain–fluid exchange along y; 0 = each grain's exact volume per cell", low=0),
        Key("richardson_zaki", float, PAPER_EXPONENT, "", "Richardson–Zaki exponent l: the drag "
            "on a grain is hindered by (1 − φ)^−(l−2) (eq. C1; the paper: 4.65)", low=2, high=10),
        Key("relaxation_fraction", float, 0.1, "", "fluid step Δt <= this × the shortest drag "
            "relaxation time m_p/c_p of a free grain", low=0, open_low=True, high=1),
        Key("fluid_viscosity", str, "eq32", "", "the fluid phase's viscosity: eq32, η_f (1 − φ)^−β "
            "(eq. 32), or clear, η_f", choices=FLUID_VISCOSITIES),
        Key("beta", float, None, "", "β of eq. (32); unset: eq. (51) with the paper's β₀ and a at "
            "the case's r, θ, Re_p", low=0),
    ),
    doc="The unresolved rung's drag law and projection (docs/unresolved.md).",
)

SECTIONS = (RUN_SECTION, PHYSICS, DIMENSIONAL, GEOMETRY, PARTICLES, GRID, FLUID, DEM, IBM,
            INIT, UNRESOLVED)

_RESOLVED_ONLY = ("dx", "cells_x", "cells_y", "cells_z", "cells", "transition_width", "dt",
                  "viscous_number", "implicit_directions")

DERIVED_DOC = {
    **{k: v for k, v in RESOLVED_DERIVED_DOC.items() if k not in _RESOLVED_ONLY},
    "dx": "Δy/d: cell height of the fluid column",
    "cells_y": "N_y: cells of the fluid column",
    "cells": "N_cells: cells of the whole grid (the column: N_y)",
    "tau_p": "Γ̇ τ_p: Stokes relaxation time ρ_p d²/(18 η_f) of a mean grain in clear fluid",
    "beta_fluid": "β of the fluid phase's viscosity η_f (1 − φ)^−β (eq. 32); 0: the clear fluid",
    "dt": "Γ̇ Δt: fluid step bound of a mean grain at φ = 0.64 (relaxation_fraction τ_p "
          "(1 − φ)^(l−2), dt_max); the run's own φ and grain speeds set it step by step",
}


def check(config: Config) -> None:
    """The resolved scene's bed checks; L_y a whole number of cells; a usable kernel width."""
    check_bed(config)
    if config["geometry"]["slope_deg"] != 0.0:
        raise ConfigError(f"geometry.slope_deg = {config['geometry']['slope_deg']:g}: the "
                          "unresolved column models a horizontal bed (slope_deg = 0)")
    height = config["geometry"]["box"][1]
    check_whole_cells(config, "y", height)
    width, dy = config["unresolved"]["kernel_width"], 1.0 / config["grid"]["cells_per_d"]
    if width != 0.0 and not 0.5 * dy <= width <= height:
        raise ConfigError(
            f"unresolved.kernel_width = {width:g}: allowed 0 (no smoothing) or from half a cell "
            f"(Δy/2 = {0.5 * dy:g} d) to L_y = {height:g} d"
        )


def derive(config: Config) -> dict[str, float]:
    """The resolved scene's bed numbers (``derive_bed``) and the column's (``DERIVED_DOC``)."""
    out = derive_bed(config)
    unresolved, run = config["unresolved"], config["run"]
    cells = float(round(config["geometry"]["box"][1] * config["grid"]["cells_per_d"]))
    tau_p = out["density_ratio"] / (18.0 * out["eta_f"])
    hindrance = (1.0 - RANDOM_CLOSE_PACKING) ** (unresolved["richardson_zaki"] - 2.0)
    out.update({
        "dx": 1.0 / config["grid"]["cells_per_d"], "cells_y": cells, "cells": cells,
        "tau_p": tau_p, "beta_fluid": fluid_beta(config, out),
        "dt": min(run["dt_max"], unresolved["relaxation_fraction"] * tau_p * hindrance),
    })
    out.update(dimensional_scales(config))
    return out


def fluid_beta(config: Config, derived: dict[str, float]) -> float:
    """β of the fluid phase's law (eq. 32): ``[unresolved] beta``, else eq. (51) with the
    paper's β₀ and a; 0 for ``fluid_viscosity = "clear"``."""
    unresolved = config["unresolved"]
    if unresolved["fluid_viscosity"] == "clear":
        return 0.0
    if unresolved["beta"] is not None:
        return float(unresolved["beta"])
    return float(beta_from_re_theta(derived["Re_p"], derived["theta"], r=derived["density_ratio"]))


def build_unresolved_simulation(config: Config) -> Simulation:
    """The ``bedload_unresolved`` simulation, initialised by ``Simulation.prepare`` as the
    resolved scene is (``initialise_unresolved``); output: the run file of ``[run] output``
    in the resolved layout, and checkpoints."""
    derived, run, unresolved = config.derived, config["run"], config["unresolved"]
    apply_thread_count(run)
    box = config["geometry"]["box"]
    column = FluidColumn(int(derived["cells_y"]), derived["dx"], derived["eta_f"], 1.0,
                         (derived["top_wall_speed"], 0.0, 0.0), dt_max=run["dt_max"])
    model = UnresolvedModel(column, loose_bed(config),
                            DragLaw(derived["eta_f"], unresolved["richardson_zaki"]),
                            box[0] * box[2], unresolved["kernel_width"], run["cfl"],
                            unresolved["relaxation_fraction"], gravity=(0.0, -derived["g"], 0.0),
                            hydrostatic_reference=(0.0, box[1], 0.0),
                            fluid_beta=derived["beta_fluid"])
    sim = Simulation(model, run["t_end"], run["dt_max"], **checkpointing(config),
                     prepare=lambda: initialise_unresolved(model, config))
    sim.time_unit = "1/Γ̇"
    attach_run_file(sim, model, config)
    return sim


def initialise_unresolved(model: Any, config: Config) -> None:
    """The resolved scene's phases (``bedload_couette.initialise_bedload``): dry settling, the
    bed held while the column's Couette flow becomes steady from the linear profile above the
    bed, release at t = 0."""
    settle_dry(model.dem, config)
    column = model.fluid
    column.velocity[0] = linear_start_profile(column.y, bed_top(model.dem.particles),
                                              column.height, column.top_velocity[0])
    hold_until_steady_then_release(model, config)


KIND = register_kind(
    SceneKind(
        name="bedload_unresolved",
        doc="the bedload cell's DEM grains in a 1-D x–z-averaged fluid with the paper's "
        "Richardson–Zaki drag (rung 1, unresolved Euler–Lagrange; App. C); units d, 1/Γ̇, ρ_f",
        sections=SECTIONS,
        build=build_unresolved_simulation,
        check=check,
        derive=derive,
        derived_doc=DERIVED_DOC,
    )
)
