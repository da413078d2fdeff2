"""Scene kind ``bedload_couette``: a granular bed sheared by a laminar Couette flow (paper Sec. II C).

Box L_x × L_y × L_z (x streamwise, y vertical, z spanwise), periodic in x and z; the bottom is
a rough wall of fixed half-grains, the top wall moves at Γ̇ h_f (h_f = clear-fluid thickness,
L_y/2 by default); N_p grains of mean diameter d with a uniform diameter dispersion.

Units: d, 1/Γ̇, ρ_f (``bedload.scaling``). The physics is given EITHER as the paper's
dimensionless set ``[physics]`` (r, Re_p, θ; unset ones take the reference case's values
2.5, 1, 0.67) OR as dimensional values ``[dimensional]`` (ρ_f, η_f, g, d, ρ_p and one of Γ̇ or
the top-wall speed), never both: a config that sets keys in both sections is rejected.
Geometry and times are always in units of d and 1/Γ̇. Code that needs physical numbers reads
them from ``config.derived`` (one source of truth), not from the two input sections.

Defaults are the paper's reference set-up (Sec. II and Table I).
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Mapping
from pathlib import PurePath
from typing import TYPE_CHECKING, Any

import numpy as np

from bedload import scaling
from bedload.coupling import CoupledModel, reduced_gravity
from bedload.dem import packing
from bedload.dem.contacts import ContactLaw
from bedload.dem.particles import FIXED, FREE
from bedload.errors import ConfigError
from bedload.fluid.model import FluidModel
from bedload.fluid.stepper import SCHEMES, cheapest_scheme, implicit_axes, viscous_dt_limit
from bedload.grid import Grid, stretched_y_faces
from bedload.io.output import attach_run_output
from bedload.io.paths import checkpointing
from bedload.progress import Progress, format_duration
from bedload.scenes import SceneKind, register_kind
from bedload.scenes._common import (
    FORCING_KEYS,
    LUBRICATION_CUTOFF,
    RUN_SECTION,
    apply_thread_count,
    coupling_parameters,
)
from bedload.scenes.refine import carry_coupled_state
from bedload.schema import Key, Section
from bedload.simulation import Simulation

if TYPE_CHECKING:
    from bedload.config import Config

LOGGER = logging.getLogger(__name__)

RANDOM_CLOSE_PACKING = 0.64
"""Largest mean solid fraction of the bed region accepted by ``check``."""

REFERENCE = scaling.Dimensionless(density_ratio=2.5, reynolds=1.0, shields=0.67)
"""The paper's reference case (Re_p, θ) = (1, 0.67), r = 2.5 (Sec. II C, Fig. 2)."""

PHYSICS = Section(
    "physics",
    (
        Key("density_ratio", float, None, "", "r = ρ_p/ρ_f; unset: 2.5", low=1, open_low=True),
        Key("reynolds", float, None, "", "particle Reynolds number Re_p = ρ_f Γ̇ d²/η_f; unset: 1",
            low=0, open_low=True),
        Key("shields", float, None, "", "Shields number θ = η_f Γ̇/((ρ_p − ρ_f) g d); unset: 0.67",
            low=0, open_low=True),
    ),
    doc="The paper's dimensionless set (Table I). Do not combine with [dimensional].",
)

DIMENSIONAL = Section(
    "dimensional",
    (
        Key("rho_f", float, None, "kg/m³", "fluid density", low=0, open_low=True),
        Key("eta_f", float, None, "Pa s", "fluid dynamic viscosity", low=0, open_low=True),
        Key("g", float, None, "m/s²", "gravitational acceleration", low=0, open_low=True),
        Key("d", float, None, "m", "mean grain diameter", low=0, open_low=True),
        Key("rho_p", float, None, "kg/m³", "grain density (> rho_f)", low=0, open_low=True),
        Key("shear_rate", float, None, "1/s", "far-field shear rate Γ̇ (or give top_wall_speed)",
            low=0, open_low=True),
        Key("top_wall_speed", float, None, "m/s",
            "top-wall speed; Γ̇ = top_wall_speed/(fluid_thickness·d) (or give shear_rate)",
            low=0, open_low=True),
    ),
    doc="Dimensional input, converted to (r, Re_p, θ) by `bedload.scaling`; all of rho_f, "
    "eta_f, g, d, rho_p and exactly one of shear_rate, top_wall_speed. Do not combine with "
    "[physics].",
)

GEOMETRY = Section(
    "geometry",
    (
        Key("box", float, (4.0, 20.0, 4.0), "d", "domain L_x, L_y, L_z (x streamwise, y vertical)",
            low=0, open_low=True, length=3),
        Key("fluid_thickness", float, None, "d",
            "clear-fluid thickness h_f over the bed; top wall moves at Γ̇ h_f; unset: L_y/2",
            low=0, open_low=True),
        Key("slope_deg", float, 0.0, "deg", "inclination α of the bed: gravity g tilted toward "
            "+x, the fluid driven by g sin α and the grains by their reduced weight's "
            "downslope part (0: the paper's horizontal bed)", low=0, high=90, open_high=True),
    ),
    doc="Domain, periodic in x and z, rough bottom wall of fixed half-grains, moving top wall.",
)


def gravity_components(g: float, slope_deg: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(g⃗, its hydrostatic part) of a bed inclined by ``slope_deg``: g⃗ = g (sin α, −cos α, 0);
    only the bed-normal part −g cos α ŷ is hydrostatic, since the x axis is periodic and the
    downslope part g sin α x̂ drives the fluid as a body force instead of building a pressure."""
    slope = math.radians(slope_deg)
    return (g * math.sin(slope), -g * math.cos(slope), 0.0), (0.0, -g * math.cos(slope), 0.0)

PARTICLES = Section(
    "particles",
    (
        Key("count", int, 170, "", "number of mobile grains N_p", low=1),
        Key("dispersion", float, 0.05, "",
            "diameters uniform in [1 − δ, 1 + δ] d (the paper's '5 % dispersion')",
            low=0, high=0.5, open_high=True),
    ),
    doc="Mobile grains (the fixed half-grains of the bottom wall come in addition).",
)

GRID = Section(
    "grid",
    (
        Key("cells_per_d", int, 10, "", "grid cells per mean diameter, d/Δx", low=2),
        Key("y_growth", float, 1.0, "", "ratio of each cell height to the one below it above the "
            "uniform part (1: uniform in y; docs/fluid.md \"Stretched y grid\")", low=1, high=1.2),
        Key("y_uniform_above_bed", float, 3.0, "d", "height above the nominal bed top "
            "(L_y − fluid_thickness) up to which Δy = Δx when y_growth > 1; a grain's forcing "
            "shell above it stops the run", low=0),
        Key("y_max_ratio", float, 4.0, "", "largest Δy/Δx of the stretched cells", low=1),
    ),
    doc="Staggered grid, Δx = Δz = d/cells_per_d; Δy = Δx, or with y_growth > 1 Δy = Δx through "
        "the bed and up to y_uniform_above_bed above it, then growing by y_growth per cell up "
        "to y_max_ratio Δx in the clear fluid below the lid.",
)

BOX_PERIODIC = (True, False, True)
"""The box's periodic axes: x and z; walls in y."""

FLUID = Section(
    "fluid",
    (Key("viscous", str, "auto", "", "implicit viscous directions: auto (the cost rule), or one of "
         + ", ".join(SCHEMES), choices=("auto", *SCHEMES)),),
    doc="The fluid solver's viscous scheme (docs/fluid.md). auto: the fluid's cost rule, which "
        "leaves factored out (chosen by name only; docs/coupling.md \"Time step\"); a resumed "
        "run keeps the scheme of its checkpoint or stops with one line.",
)

DEM = Section(
    "dem",
    (
        Key("restitution", float, 0.7, "", "dry restitution coefficient e", low=0, open_low=True,
            high=1),
        Key("stiffness_ratio", float, 0.2857, "", "tangential/normal stiffness k_t/k_n", low=0,
            open_low=True),
        Key("friction", float, 0.25, "", "Coulomb friction coefficient μ", low=0),
        Key("collision_time", float, 1e-3, "sqrt(d/g)", "contact duration t_col (paper: <= 1e-3)",
            low=0, open_low=True),
        Key("steps_per_collision", int, 50, "", "DEM steps per contact, t_col/Δt_DEM", low=10),
        Key("lubrication", bool, False, "", "add a lubrication force near contact (paper: off)"),
        LUBRICATION_CUTOFF,
    ),
    doc="Soft-sphere contacts (Sec. II B): linear spring-dashpot, tangential spring with "
    "Coulomb slip, third-order Gear predictor-corrector.",
)

IBM = Section(
    "ibm",
    (
        Key("transition_width", float, 1.3, "Δx", "width Δ_α of the α_IBM transition", low=0,
            open_low=True),
        # forcing_subloops and subloop_projection default to bedload.coupling.BEDLOAD_SCHEME
        # (tests/coupling/test_coupling_stability.py); the paper's scheme: 2 and false
        Key("forcing_subloops", int, 3, "", "forcing/Crank-Nicolson subloops per RK substep "
            "(the paper: 2)", low=1),
        # default = bedload.coupling.VIRTUAL_MASS_COEFFICIENT (tests/coupling/test_coupling_stability.py)
        Key("virtual_mass", float, 0.0, "", "C_v of the virtual-mass stabilisation "
            "(docs/coupling.md; 0 = the paper's explicit coupling)", low=0),
        Key("subloop_projection", bool, True, "", "end each forcing subloop but the last with "
            "a projection (docs/coupling.md \"Stability\"; false = the paper's subloop)"),
        *FORCING_KEYS,
        Key("markers_every_substep", bool, True, "", "rebuild the markers at every RK substep; "
            "false: once per fluid step, lagging the grains by their displacement over the step "
            "(validation case ibm_markers_once_per_step)"),
    ),
    doc="Immersed boundary (Sec. II A).",
)

INIT = Section(
    "init",
    (
        Key("settle_max_time", float, 50.0, "sqrt(d/g)", "longest dry settling phase", low=0,
            open_low=True),
        Key("settle_tolerance", float, 1e-6, "m g d",
            "dry settling ends when the mean grain kinetic energy falls below this", low=0,
            open_low=True),
        Key("couette_tolerance", float, 1e-4, "Γ̇d",
            "fixed-bed Couette phase ends when the velocity changes less than this per 1/Γ̇",
            low=0, open_low=True),
        Key("couette_max_time", float, None, "1/Γ̇",
            "longest fixed-bed Couette phase; unset: 2 h_f²/ν", low=0, open_low=True),
    ),
    doc="Initial state (Sec. II C): dry settling, then the bed held fixed while the Couette "
    "flow becomes steady (started from the linear profile), then release at t = 0.",
)

SECTIONS = (RUN_SECTION, PHYSICS, DIMENSIONAL, GEOMETRY, PARTICLES, GRID, FLUID, DEM, IBM, INIT)

DERIVED_DOC = {
    "density_ratio": "r: density ratio ρ_p/ρ_f",
    "Re_p": "Re_p: particle Reynolds number ρ_f Γ̇ d²/η_f",
    "theta": "θ: Shields number η_f Γ̇/((ρ_p − ρ_f) g d)",
    "Ga": "Ga: Galileo number sqrt(Re_p/θ)",
    "St": "St: Stokes number r Re_p",
    "eta_f": "η_f/(ρ_f Γ̇ d²): fluid viscosity (= 1/Re_p)",
    "g": "g/(Γ̇² d): gravity (= 1/((r − 1) θ Re_p)), pointing to −y",
    "V_s": "V_s/(Γ̇d): Stokes velocity (ρ_p − ρ_f) g d²/(18 η_f) = 1/(18 θ)",
    "fluid_thickness": "h_f/d: clear-fluid thickness",
    "top_wall_speed": "U_top/(Γ̇d): top-wall speed Γ̇ h_f",
    "Re_B": "Re_B: bulk Reynolds number ρ_f Γ̇ h_f²/(2 η_f)",
    "viscous_time": "Γ̇ h_f²/ν: diffusion time of the fluid layer",
    "couette_max_time": "Γ̇ t_couette: longest fixed-bed Couette phase",
    "t_col": "Γ̇ t_col: contact duration",
    "dt_dem": "Γ̇ Δt_DEM: DEM time step t_col/steps_per_collision",
    "dem_steps_per_time_unit": "1/(Γ̇ Δt_DEM): DEM steps per 1/Γ̇",
    "dem_steps": "N_DEM: DEM steps to t_end",
    "k_n": "k_n/(ρ_f Γ̇² d³): normal stiffness for a pair of mean grains (m_eff = m/2)",
    "gamma_n": "γ_n/(ρ_f Γ̇ d³): normal damping for that pair",
    "k_t": "k_t/(ρ_f Γ̇² d³): tangential stiffness",
    "dx": "Δx/d: grid spacing",
    "cells_x": "N_x: cells along x",
    "cells_y": "N_y: cells along y",
    "uniform_top": "height (d) up to which Δy = Δx (L_y on a uniform grid)",
    "cells_z": "N_z: cells along z",
    "cells": "N_x N_y N_z: grid cells",
    "transition_width": "Δ_α/d: IBM transition width",
    "particles": "N_p: mobile grains",
    "bed_solid_fraction": "φ_bed: grain volume / box volume below the fluid layer",
    "dt": "Γ̇ Δt: fluid time step once started (CFL, viscous limit, dt_max)",
    "viscous_number": "ν Δt/Δx²: along x and z, and along y where Δy = Δx (all of it on a uniform grid)",
    "implicit_directions": "n_implicit: implicit viscous directions of the fluid scheme (1 = y, 3 = all)",
    "length_scale_m": "d [m]: length unit (dimensional input only)",
    "time_scale_s": "1/Γ̇ [s]: time unit (dimensional input only)",
    "velocity_scale_m_s": "Γ̇d [m/s]: velocity unit (dimensional input only)",
    "stress_scale_pa": "ρ_f Γ̇² d² [Pa]: stress unit (dimensional input only)",
}


def _given(section: Mapping[str, Any]) -> list[str]:
    return [k for k, v in section.items() if v is not None]


def _fmt_box(box: tuple[float, ...]) -> str:
    return "[" + ", ".join(f"{b:g}" for b in box) + "]"


def dimensionless(config: Config) -> tuple[scaling.Dimensionless, float]:
    """(r, Re_p, θ) of the config and the shear rate in the input units (1 if dimensionless)."""
    dim = config["dimensional"]
    if not _given(dim):
        phys = config["physics"]
        return (
            scaling.Dimensionless(
                density_ratio=_or(phys["density_ratio"], REFERENCE.density_ratio),
                reynolds=_or(phys["reynolds"], REFERENCE.reynolds),
                shields=_or(phys["shields"], REFERENCE.shields),
            ),
            1.0,
        )
    shear = dim["shear_rate"]
    if shear is None:
        shear = scaling.shear_rate_from_wall_speed(
            dim["top_wall_speed"], fluid_thickness(config) * dim["d"]
        )
    numbers = scaling.dimensionless_from_dimensional(
        dim["rho_f"], dim["eta_f"], dim["g"], dim["d"], dim["rho_p"], shear
    )
    return numbers, shear


def _or(value: float | None, default: float) -> float:
    return default if value is None else value


def fluid_thickness(config: Config) -> float:
    """h_f in units of d (L_y/2 unless set)."""
    value = config["geometry"]["fluid_thickness"]
    return config["geometry"]["box"][1] / 2.0 if value is None else value


def check(config: Config) -> None:
    """Cross-key checks; each failure is one line naming the key, its value and what is allowed."""
    check_bed(config)
    box = config["geometry"]["box"]
    cells_per_d = config["grid"]["cells_per_d"]
    for axis, length in zip("xyz", box, strict=False):
        check_whole_cells(config, axis, length)
    width = config["ibm"]["transition_width"]
    if width / cells_per_d >= 0.5:
        raise ConfigError(
            f"ibm.transition_width = {width:g}: Δ_α = {width:g} Δx = {width / cells_per_d:g} d "
            f"is not smaller than a grain radius at grid.cells_per_d = {cells_per_d}; allowed: "
            f"< {cells_per_d / 2:g}"
        )


def check_whole_cells(config: Config, axis: str, length: float) -> None:
    """``length`` (a side of the box along ``axis``) is a whole number of cells d/cells_per_d."""
    cells_per_d = config["grid"]["cells_per_d"]
    cells = length * cells_per_d
    if abs(cells - round(cells)) > 1e-9 * max(1.0, cells):
        raise ConfigError(
            f"geometry.box = {_fmt_box(config['geometry']['box'])}: L_{axis} = {length:g} d is "
            f"not a whole number of cells Δx = d/{cells_per_d} (grid.cells_per_d); allowed: "
            f"multiples of {1 / cells_per_d:g}"
        )


def check_bed(config: Config) -> None:
    """The checks of the cell and its grains that every bedload rung shares: the physics given
    one way, every side larger than a grain, the fluid layer below the lid, the grains below
    random close packing under it."""
    phys, dim = _given(config["physics"]), _given(config["dimensional"])
    if phys and dim:
        raise ConfigError(
            f"physics.{phys[0]} and dimensional.{dim[0]} are both set: give either the "
            "dimensionless set [physics] or dimensional values [dimensional], not both"
        )
    if dim:
        _check_dimensional(config)
    box = config["geometry"]["box"]
    largest = 1.0 + config["particles"]["dispersion"]
    for axis, length in zip("xyz", box, strict=False):
        if length <= largest:
            raise ConfigError(
                f"geometry.box = {_fmt_box(box)}: L_{axis} = {length:g} d is not larger than "
                f"the largest grain ({largest:g} d); allowed: every side > {largest:g}"
            )
    h_f = fluid_thickness(config)
    if h_f >= box[1]:
        raise ConfigError(
            f"geometry.fluid_thickness = {h_f:g}: must be smaller than L_y = {box[1]:g} d"
        )
    phi = bed_solid_fraction(config)
    if phi > RANDOM_CLOSE_PACKING:
        count = config["particles"]["count"]
        raise ConfigError(
            f"particles.count = {count}: the grains need a solid fraction {phi:.3g} below the "
            f"fluid layer (L_y − h_f = {box[1] - h_f:g} d); allowed: <= {RANDOM_CLOSE_PACKING}"
        )


def _check_dimensional(config: Config) -> None:
    dim = config["dimensional"]
    missing = [k for k in ("rho_f", "eta_f", "g", "d", "rho_p") if dim[k] is None]
    if missing:
        raise ConfigError(
            f"dimensional.{missing[0]} is missing: dimensional input needs rho_f, eta_f, g, d, "
            "rho_p and one of shear_rate, top_wall_speed"
        )
    if (dim["shear_rate"] is None) == (dim["top_wall_speed"] is None):
        raise ConfigError(
            f"dimensional.shear_rate = {dim['shear_rate']!r}, dimensional.top_wall_speed = "
            f"{dim['top_wall_speed']!r}: give exactly one of them"
        )
    if dim["rho_p"] <= dim["rho_f"]:
        raise ConfigError(
            f"dimensional.rho_p = {dim['rho_p']:g}: grains must be denser than the fluid; "
            f"allowed: > rho_f = {dim['rho_f']:g}"
        )


def bed_solid_fraction(config: Config) -> float:
    """Grain volume over the box volume below the clear-fluid layer."""
    lx, ly, lz = config["geometry"]["box"]
    particles = config["particles"]
    volume = particles["count"] * math.pi / 6.0 * scaling.mean_cube_uniform(particles["dispersion"])
    return volume / (lx * lz * (ly - fluid_thickness(config)))


def uniform_cells_y(config: Config) -> int | None:
    """How many cells from the bottom wall have Δy = Δx when y is stretched (``y_growth`` > 1):
    up to the nominal bed top (L_y − fluid_thickness) plus ``y_uniform_above_bed``, where the
    grains and their forcing shells are (the IBM needs Δy = Δx); None for a uniform y, or when
    that height reaches the lid."""
    grid, box = config["grid"], config["geometry"]["box"]
    if grid["y_growth"] == 1.0:
        return None
    top = box[1] - fluid_thickness(config) + grid["y_uniform_above_bed"]
    cells = math.ceil(top * grid["cells_per_d"] - 1e-9)
    return cells if cells < round(box[1] * grid["cells_per_d"]) else None


def y_faces(config: Config) -> tuple[float, ...] | None:
    """The grid's y face heights (``bedload.grid.stretched_y_faces``), None for a uniform y."""
    uniform = uniform_cells_y(config)
    if uniform is None:
        return None
    grid = config["grid"]
    return stretched_y_faces(uniform, 1.0 / grid["cells_per_d"], config["geometry"]["box"][1],
                             grid["y_growth"], grid["y_max_ratio"])


def derive(config: Config) -> dict[str, float]:
    """Every derived number of the scene, in units d, 1/Γ̇, ρ_f (see ``DERIVED_DOC``)."""
    out = derive_bed(config)
    box = config["geometry"]["box"]
    cells_per_d = config["grid"]["cells_per_d"]
    cells = [round(length * cells_per_d) for length in box]
    faces = y_faces(config)
    if faces is not None:
        cells[1] = len(faces) - 1
    out.update({
        "dx": 1.0 / cells_per_d,
        "cells_x": float(cells[0]),
        "cells_y": float(cells[1]),
        "cells_z": float(cells[2]),
        "cells": float(cells[0] * cells[1] * cells[2]),
        "uniform_top": box[1] if faces is None else uniform_cells_y(config) / cells_per_d,
        "transition_width": config["ibm"]["transition_width"] / cells_per_d,
    })

    dt, scheme = scene_time_step(config, out)
    out["dt"] = dt
    out["viscous_number"] = out["eta_f"] * dt * cells_per_d**2
    out["implicit_directions"] = float(sum(implicit_axes(scheme)))
    out.update(dimensional_scales(config))
    return out


def derive_bed(config: Config) -> dict[str, float]:
    """The derived numbers of the cell, its grains and their contacts that every bedload rung
    with a DEM shares (``DERIVED_DOC``): the physics, the Couette flow, the DEM step."""
    numbers, _ = dimensionless(config)
    dem = config["dem"]
    h_f = fluid_thickness(config)
    eta_f, g = numbers.viscosity, numbers.gravity
    t_col = scaling.collision_time(g, 1.0, dem["collision_time"])
    dt_dem = scaling.dem_time_step(t_col, dem["steps_per_collision"])
    pair_mass = scaling.grain_mass(1.0, numbers.density_ratio) / 2.0
    k_n, gamma_n = scaling.contact_parameters(dem["restitution"], t_col, pair_mass)
    t_visc = scaling.viscous_time(h_f, eta_f)
    couette_max = config["init"]["couette_max_time"]
    return {
        "density_ratio": numbers.density_ratio,
        "Re_p": numbers.reynolds,
        "theta": numbers.shields,
        "Ga": numbers.galileo,
        "St": numbers.stokes,
        "eta_f": eta_f,
        "g": g,
        "V_s": numbers.settling_velocity,
        "fluid_thickness": h_f,
        "top_wall_speed": scaling.top_wall_speed(1.0, h_f),
        "Re_B": scaling.bulk_reynolds(numbers.reynolds, h_f),
        "viscous_time": t_visc,
        "couette_max_time": 2.0 * t_visc if couette_max is None else couette_max,
        "t_col": t_col,
        "dt_dem": dt_dem,
        "dem_steps_per_time_unit": 1.0 / dt_dem,
        "dem_steps": config["run"]["t_end"] / dt_dem,
        "k_n": k_n,
        "gamma_n": gamma_n,
        "k_t": dem["stiffness_ratio"] * k_n,
        "particles": float(config["particles"]["count"]),
        "bed_solid_fraction": bed_solid_fraction(config),
    }


def dimensional_scales(config: Config) -> dict[str, float]:
    """The units in SI of a config with ``[dimensional]`` input (none otherwise)."""
    if not _given(config["dimensional"]):
        return {}
    _, shear_rate = dimensionless(config)
    dim = config["dimensional"]
    return {"length_scale_m": dim["d"], "time_scale_s": 1.0 / shear_rate,
            "velocity_scale_m_s": shear_rate * dim["d"],
            "stress_scale_pa": dim["rho_f"] * (shear_rate * dim["d"]) ** 2}


def run_scales(config: Config) -> dict[str, Any]:
    """The ``/scales`` attributes of a run file of this scene (units d, 1/Γ̇, ρ_f)."""
    derived = config.derived
    return {
        "rho_f": 1.0,
        "eta_f": derived["eta_f"],
        "density_ratio": derived["density_ratio"],
        "d": 1.0,
        "g": gravity_components(derived["g"], config["geometry"]["slope_deg"])[0],
        "shear_rate": 1.0,
    }


def run_geometry(config: Config) -> dict[str, Any]:
    """The ``/geometry`` attributes of a run file of this scene."""
    derived = config.derived
    return {
        "box": tuple(config["geometry"]["box"]),
        "dx": derived["dx"],
        "periodic": (True, False, True),
        "wall_velocity_top": (derived["top_wall_speed"], 0.0, 0.0),
        "ny": int(derived["cells_y"]),
        **({} if (faces := y_faces(config)) is None else {"y_faces": faces}),
    }


def scene_time_step(config: Config, derived: Mapping[str, float] | None = None
                    ) -> tuple[float, str]:
    """(Δt, fluid scheme) the scene runs at once started: the advective CFL target at the lid
    speed, the explicit viscous limit of the scheme (``viscous_scheme``), ``dt_max`` (the
    grains' own limit binds only while they accelerate; the start-up ramp of
    ``bedload.fluid.stepper.startup_dt_limit`` only for the first steps)."""
    derived, run = derived if derived is not None else config.derived, config["run"]
    scheme = viscous_scheme(config, derived)
    dt = min(run["dt_max"], run["cfl"] * derived["dx"] / derived["top_wall_speed"],
             viscous_dt_limit(scheme, derived["eta_f"], derived["dx"]))
    return dt, scheme


def viscous_scheme(config: Config, derived: Mapping[str, float] | None = None) -> str:
    """``[fluid] viscous``, or with ``auto`` the fluid's cost rule
    (``bedload.fluid.stepper.cheapest_scheme``; docs/decisions.md, 44 and 48)."""
    chosen = config["fluid"]["viscous"]
    if chosen != "auto":
        return chosen
    derived, run = derived if derived is not None else config.derived, config["run"]
    return cheapest_scheme(derived["dx"], BOX_PERIODIC, derived["eta_f"], derived["top_wall_speed"],
                           run["cfl"], run["dt_max"])


UNRECORDED_SCHEME_KEYS = {"forcing": "subloops", "lubrication": False}
"""What a benchmark entry written before a scheme key existed ran with: that key's default."""
UNRECORDED_VISCOUS_SCHEME = "y"
"""The fluid scheme of a ``coupled`` benchmark entry that does not record it: the cost rule's
choice on both of its boxes (Re_p = 1, d/Δx = 10 and 5)."""


def estimate_wall_s(config: Config, benchmarks: Mapping[str, Any]) -> tuple[float, str] | None:
    """Wall time of the whole run, initialisation included, from the ``coupled`` benchmark entry
    of the run's coupling scheme nearest in cells: its fluid and IBM time per step scaled with
    the number of cells and its DEM time per DEM step, at the scene's own Δt
    (``scene_time_step``) and Δt_DEM, over t_end plus the longest fixed-bed Couette phase (an
    upper bound: that phase usually meets its tolerance sooner, and holds the grains)."""
    ibm = config["ibm"]
    scheme = {"forcing_subloops": ibm["forcing_subloops"],
              "subloop_projection": ibm["subloop_projection"], "forcing": ibm["forcing"],
              "markers_every_substep": ibm["markers_every_substep"],
              "lubrication": config["dem"]["lubrication"]}
    measured = [e for e in benchmarks.get("coupled", {}).get("scenes", [])
                if e.get("ms_per_step") and e.get("cells") and e.get("dem_steps_per_fluid_step")]

    def matching(keys: dict[str, Any]) -> list[dict[str, Any]]:
        return [e for e in measured
                if all(e.get(k, UNRECORDED_SCHEME_KEYS.get(k)) == v for k, v in keys.items())]

    entries, caveat = matching(scheme), ""
    if not entries and scheme["lubrication"]:  # the scheme measured without lubrication
        entries = matching({k: v for k, v in scheme.items() if k != "lubrication"})
        caveat = ", measured without lubrication"
    if not entries:
        return None
    dt, fluid_scheme = scene_time_step(config)
    # the run's fluid scheme where the benchmark has it, else the nearest coupling entry
    same_fluid = [e for e in entries if e.get("viscous_scheme", UNRECORDED_VISCOUS_SCHEME) == fluid_scheme]
    entries = same_fluid or entries
    derived = config.derived
    cells = derived["cells"]
    nearest = min(entries, key=lambda e: abs(math.log(e["cells"] / cells)))
    dem_ms = nearest.get("breakdown", {}).get("dem", 0.0)
    dem_ms_per_dem_step = dem_ms / nearest["dem_steps_per_fluid_step"]
    fluid_ms = (nearest["ms_per_step"] - dem_ms) * cells / nearest["cells"]
    simulated = config["run"]["t_end"] + derived["couette_max_time"]
    steps = simulated / dt
    seconds = 1e-3 * (steps * fluid_ms + simulated / derived["dt_dem"] * dem_ms_per_dem_step)
    label = nearest.get("label", "")
    return seconds, (
        f"at most: t_end + {derived['couette_max_time']:g}/Γ̇ of fixed-bed flow in "
        f"{steps:.3g} steps of Δt = {dt:.3g} (fluid scheme {fluid_scheme}); from benchmark "
        f"'coupled' {label} ({nearest['cells']} cells, {nearest['ms_per_step']:.3g} ms per step, "
        f"{nearest.get('threads', '?')} threads{caveat}), fluid and IBM time scaled with the "
        f"cells, DEM time per DEM step"
    )


def carry_state(model: Any, state: dict[str, Any]) -> None:
    """Another run's coupled state on this config's grid (``bedload.scenes.refine``)."""
    carry_coupled_state(model, state)


def build_bedload_simulation(config: Any) -> Any:
    """The ``bedload_couette`` simulation, initialised as in the paper (Sec. II C) by
    ``Simulation.prepare`` (which ``run()`` calls unless it resumes from a checkpoint, so a
    resumed run does not repeat the initialisation):

    1. dry settling of the grains on the rough wall of fixed half-grains (DEM only, full g);
    2. the bed held fixed while the Couette flow becomes steady, started from the linear
       profile between the bed top and the lid, stopped when the velocity changes by less than
       ``init.couette_tolerance`` per 1/Γ̇ (or at ``init.couette_max_time``);
    3. release at t = 0: the grains become free, the DEM history restarts from the current forces.
    Output: the run file of ``[run] output`` (series, snapshots with particles and planes) and
    checkpoints (``[run] checkpoint_interval``).
    """
    derived, run = config.derived, config["run"]
    apply_thread_count(run)
    dem_cfg = config["dem"]
    box = tuple(config["geometry"]["box"])
    dem = loose_bed(config)
    # the fluid's equations carry no hydrostatic gravity (docs/coupling.md); the grains carry
    # the reduced gravity of the whole vector (loose_bed), the buoyancy added explicitly
    gravity, hydrostatic = gravity_components(derived["g"], config["geometry"]["slope_deg"])
    cells = (int(derived["cells_x"]), int(derived["cells_y"]), int(derived["cells_z"]))
    top = (derived["top_wall_speed"], 0.0, 0.0)
    zero = (0.0, 0.0, 0.0)
    grid = Grid(cells, derived["dx"], BOX_PERIODIC, ((zero, zero), (zero, top), (zero, zero)),
                y_faces=y_faces(config))
    fluid = FluidModel(grid, derived["eta_f"], 1.0, scheme=viscous_scheme(config), cfl=run["cfl"], dt_max=run["dt_max"],
                       body_force=(gravity[0], 0.0, 0.0))
    params = coupling_parameters(config["ibm"], lubrication=dem_cfg["lubrication"],
                                 lubrication_cutoff=dem_cfg["lubrication_cutoff"])
    # referred to the lid above the box's centre, so that the planes' hydrostatic part (taken at
    # the centre, bedload.upscaling.source) and the grains' agree for a tilted gravity too
    model = CoupledModel(fluid, dem, params, hydrostatic,
                         hydrostatic_reference=(0.5 * box[0], box[1], 0.5 * box[2]))
    sim = Simulation(model, run["t_end"], run["dt_max"], **checkpointing(config),
                     prepare=lambda: initialise_bedload(model, config))
    sim.time_unit = "1/Γ̇"
    attach_run_file(sim, model, config)
    return sim


def loose_bed(config: Config) -> Any:
    """The ``DemSystem`` of the scene before settling (``bedload.dem.packing.loose_bed``: the
    rough wall of fixed half-grains and the grains in a loose random state, ``[run] seed``),
    integrating the reduced gravity (1 − ρ_f/ρ_p) g: the fluid's buoyancy is explicit."""
    derived, dem_cfg, particles = config.derived, config["dem"], config["particles"]
    box = config["geometry"]["box"]
    law = ContactLaw(dem_cfg["restitution"], derived["t_col"], dem_cfg["stiffness_ratio"],
                     dem_cfg["friction"])
    dem = packing.loose_bed(particles["count"], box[0], box[2], law, derived["density_ratio"],
                            np.random.default_rng(config["run"]["seed"]),
                            width=particles["dispersion"], gravity=derived["g"],
                            steps_per_contact=dem_cfg["steps_per_collision"])
    gravity = gravity_components(derived["g"], config["geometry"]["slope_deg"])[0]
    dem.gravity[:] = reduced_gravity(gravity, derived["density_ratio"])
    return dem


def initialise_bedload(model: Any, config: Any) -> None:
    """Phases 1–3 of ``build_bedload_simulation`` on a freshly built model; clocks end at 0."""
    settle_dry(model.dem, config)
    model.place_markers()
    fluid = model.fluid
    box, top = fluid.grid.box, fluid.grid.wall_velocity[1][1][0]
    surface = bed_top(model.dem.particles)
    fluid.set_velocity((
        lambda x, y, z: linear_start_profile(y, surface, box[1], top),
        lambda x, y, z: 0.0 * y, lambda x, y, z: 0.0 * y,
    ))
    hold_until_steady_then_release(model, config)


def settle_dry(dem: Any, config: Any) -> None:
    """Phase 1: the grains settle on the rough wall under full g, without fluid (no buoyancy,
    no added inertia); the DEM's reduced gravity and virtual mass are restored after."""
    g, init = config.derived["g"], config["init"]
    reduced, virtual = dem.gravity.copy(), dem.virtual_mass.copy()
    normal = gravity_components(g, config["geometry"]["slope_deg"])[1]
    dem.gravity[:] = normal  # the bed settles under the bed-normal part of gravity
    dem.set_virtual_mass(np.zeros_like(virtual))  # dry settling: no fluid, no added inertia
    clock = time.monotonic()
    settled = packing.settle(dem, -normal[1], init["settle_tolerance"],
                             max_time=init["settle_max_time"] / math.sqrt(g))
    LOGGER.info(f"dry settling: {settled * math.sqrt(g):.4g} sqrt(d/g) in "
                f"{format_duration(time.monotonic() - clock)}")
    dem.set_virtual_mass(virtual)
    dem.gravity[:] = reduced


def bed_top(particles: Any) -> float:
    """Height of the highest point of a free grain (0 without free grains)."""
    free = particles.kind == FREE
    if not free.any():
        return 0.0
    return float(np.max(particles.position[free, 1] + particles.radius[free]))


def linear_start_profile(y: np.ndarray, surface: float, height: float, top: float) -> np.ndarray:
    """The fixed-bed phase's starting velocity: 0 below the bed top ``surface``, linear up to
    the lid speed ``top`` at ``height``."""
    return top * np.clip((y - surface) / (height - surface), 0.0, 1.0)


def hold_until_steady_then_release(model: Any, config: Any) -> None:
    """Phases 2–3: the grains held fixed while the flow becomes steady (``steady_couette``),
    then released with their DEM history restarted from the current forces; every clock is
    set to 0. ``model`` has ``dem``, ``fluid`` (``time``, ``iteration``, ``velocity``,
    ``stable_dt()``), ``grains_held``, ``time``, ``iteration`` and ``time_step``."""
    fluid, dem, derived, init = model.fluid, model.dem, config.derived, config["init"]
    p = dem.particles
    free = p.kind == FREE
    p.kind[free] = FIXED
    model.grains_held = not np.any(p.kind != FIXED)
    steady_couette(model, init["couette_tolerance"], derived["couette_max_time"])
    model.grains_held = False
    p.kind[free] = FREE
    dem.initialise_accelerations()
    fluid.time, fluid.iteration = 0.0, 0
    model.time, model.iteration = 0.0, 0
    dem.time = 0.0


def steady_couette(model: Any, tolerance: float, max_time: float) -> float:
    """Advance the fixed-bed flow until max |Δu| per unit time < ``tolerance``; returns the time."""
    fluid = model.fluid
    start = fluid.time
    previous = fluid.velocity[0].copy()
    mark = fluid.time
    change = math.inf
    progress = Progress("fixed-bed Couette", 0.0, max_time)
    while fluid.time - start < max_time:
        model.time_step(min(fluid.stable_dt(), max_time - (fluid.time - start)))
        if fluid.time - mark >= 1.0:
            change = float(np.max(np.abs(fluid.velocity[0] - previous))) / (fluid.time - mark)
            if change < tolerance:
                break
            previous[...] = fluid.velocity[0]
            mark = fluid.time
        progress.update(fluid.time - start, {"max |Δu|/Δt": change, "tolerance": tolerance})
    LOGGER.info(f"fixed-bed Couette phase: {fluid.time - start:.4g}/Γ̇ "
                f"(velocity change {change:.3g} per 1/Γ̇, tolerance {tolerance:g}) in "
                f"{format_duration(progress.elapsed())}")
    return fluid.time - start


def attach_run_file(sim: Any, model: Any, config: Any) -> None:
    """Series and snapshot callbacks writing ``[run] output`` (docs/hdf5.md);
    a run resumed from a checkpoint reopens the file at the checkpoint's time."""
    # the planes hold the full pressure; force_hydro lacks the buoyancy (reduced gravity)
    scales = {**run_scales(config), "hydrostatic_in_pressure": True,
              "hydrostatic_reference": tuple(model.hydrostatic_reference),
              "buoyancy_in_force_hydro": False}
    attach_run_output(sim, model, config, scales, run_geometry(config))


TINY_CASE: dict[str, dict[str, Any]] = {
    "scene": {"kind": "bedload_couette"},
    "run": {"t_end": 0.6, "threads": 1},
    "geometry": {"box": [3.0, 4.0, 3.0], "fluid_thickness": 2.0},
    "particles": {"count": 12},
    "grid": {"cells_per_d": 4},
    "init": {"couette_max_time": 1.0},
}
"""The smallest case of the scene: the reference physics (r = 2.5, Re_p = 1, θ = 0.67) with 12
grains in a 3 × 4 × 3 d box at d/Δx = 4, on one thread (on a box of this size a parallel region
costs more than it saves). A run to t = 0.6 takes seconds; the end-to-end tests of the bedload
scenes and the validation case ``bedload_release_time_step`` start from it."""


def tiny_case(**changes: Mapping[str, Any]) -> str:
    """TOML text of ``TINY_CASE`` with ``changes`` (section name → keys) merged in, e.g.
    ``tiny_case(run={"output": "tiny.h5"}, physics={"shields": 0.4})``."""
    document = {name: dict(keys) for name, keys in TINY_CASE.items()}
    for name, keys in changes.items():
        document.setdefault(name, {}).update(keys)
    return "".join(f"[{name}]\n" + "".join(f"{key} = {_toml_value(value)}\n" for key, value in keys.items())
                   for name, keys in document.items())


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (str, PurePath)):
        return json.dumps(str(value))  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


KIND = register_kind(
    SceneKind(
        name="bedload_couette",
        doc="Granular bed sheared by a laminar Couette flow (IBM-DEM; Fry et al. 2024, Sec. II C); "
        "units d, 1/Γ̇, ρ_f",
        sections=SECTIONS,
        build=build_bedload_simulation,
        check=check,
        derive=derive,
        derived_doc=DERIVED_DOC,
        estimate_wall_s=estimate_wall_s,
        carry_state=carry_state,
    )
)
