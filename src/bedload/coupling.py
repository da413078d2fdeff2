"""The one time loop of the IBM–DEM coupling (paper Sec. II A–B; docs/coupling.md).

``CoupledModel.time_step`` is the whole loop. Per Runge–Kutta substep k (length Δt_k = α_kΔt):

1. markers of every grain at its current position (``ImmersedBoundary.place``; between steps
   the markers always sit at the grains' positions, so substep 0 reuses them);
2. fluid predictor without particles (explicit terms and predictor in one pass;
   ``FluidModel.explicit_rhs_and_predictor``);
3. ``forcing_subloops`` times: IBM force increment of eq. (3) from the current predictor →
   unsteady Stokes (Crank–Nicolson) solve with the accumulated force → predictor updated
   (with ``subloop_projection``, and for every subloop but the last: → projected, pressure
   updated);
4. projection (divergence-free u^k, p^k);
5. hydrodynamic force and torque of eqs. (6)–(7) from the forcing and the change of the fluid
   velocity inside each grain (``bedload.ibm.loads``);
6. DEM subcycles over Δt_k (Δt_DEM = t_col/50, a shorter remainder step last) with the
   hydrodynamic load held while contacts and gravity are updated every DEM step; with the
   virtual-mass stabilisation (``VirtualMass``, default C_v = ``VIRTUAL_MASS_COEFFICIENT``) the
   grains carry the extra inertia C_v ρ_f V_p and the held load the matching explicit term; with
   the hydrodynamic virtual mass (``HydroVirtualMass``, off by default) the held load is the
   hydrodynamic load relaxed towards the substep's own with weight m_p/(m_p + C_h ρ_f V_p). With the
   optional lubrication of Appendix D on, the lubrication force is re-evaluated before every DEM
   step in the same compiled call (it is stiff: holding it would be unstable).

Gravity is not in the fluid equations; the DEM uses the reduced gravity (1 − ρ_f/ρ_p) g, i.e.
the buoyancy is added explicitly (docs/ibm.md). Grains are free, fixed or prescribed (constant
velocity and rotation) — the DEM's particle kinds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from bedload.dem.lubrication import PAIR_SKIN, CandidatePairs, Lubrication, pair_contacts
from bedload.dem.particles import FREE
from bedload.dem.system import DemSystem
from bedload.errors import ConfigError
from bedload.fluid.model import FluidModel
from bedload.grid import Grid
from bedload.ibm import ForcingSums, HydroLoads, ImmersedBoundary, NodeSet, hydrodynamic_loads
from bedload.ibm.boundary import FieldMoments
from bedload.ibm.planes import fluid_plane_means
from bedload.io.fields import cell_fields, field_layout
from bedload.timers import Timers

CALIBRATED_RADIUS_SHIFT = 0.124
"""Optional hydrodynamic-radius correction (cells), calibrated ONCE on one case and frozen:
Zick & Homsy's K at φ = 0.064, d/Δx = 9.93, 2 forcing subloops, Δt ν/Δx² = 0.5 (K = 2.648 at
shift 0, 2.974 at 0.25, linear interpolation to 2.810; docs/ibm.md). Off by default."""


CONVERGED_RETRACTION = 0.0796
"""Retraction c_r (cells) of the converged forcing's α profile, centred on R − c_r Δx
(``radius_shift`` = −c_r): calibrated ONCE by ``scripts/calibrate_retraction.py`` (Zick &
Homsy's K = 4.292 at φ = 0.125, d/Δx = 9.93, from the mean K of three placements of the sphere
on the grid, interpolated linearly between the scanned c_r = 0.07 and 0.08) and frozen
(docs/ibm.md "The converged forcing")."""


CONVERGED_RELAXATION = 1.0
"""Default ω of the converged forcing (``CouplingParameters.relaxation``): each increment removes
the whole slip. ω sets how fast the carried force approaches its fixed point, not the fixed
point (the steady drag of an array is the same to 6 digits at ω = 1 and 0.5). A smaller ω damps
the increment's 1/Δt_k feedback through the pore fluid that blows the dense free bed up within
tens of steps at ω = 1, but then the inner fluid no longer follows a grain within one
increment, Kempe's inner-fluid term no longer cancels the increment's reaction, and a light
free grain goes unstable: the torque-free sphere in shear (r = 1) at ω = 0.25
(docs/ibm.md "The converged forcing"; ``stability_kicked_bed``, ``stability_released_bed``)."""


VIRTUAL_MASS_COEFFICIENT = 0.0
"""Default C_v of the virtual-mass stabilisation: 0, the paper's explicit scheme. C_v = 1 damps
the bedload scene's top-layer instability without curing it (docs/coupling.md "Stability");
every validation record is of the default, so the default changes only with all of them."""


FORCING_SCHEMES = ("subloops", "converged")
CAPPED_INCREMENT_ALPHA = 0.25
"""α_cap of the ``capped`` increment: the nodes of α >= α_cap take the whole slip, the outer
shell the fraction α/α_cap. Chosen on the demo bed (d/Δx = 5, Δt = 0.005, every grain free,
``enclosed_fluid`` mass source): stable over 150 steps at α_cap = 0.25 (and at Δt = 0.01 and
0.0025), growing at 0.1 and blowing up at 1/30 (docs/notes/2026-12-21-enclosed-fluid.md)."""

INCREMENTS = {"full": 0.0, "alpha": 1.0, "capped": CAPPED_INCREMENT_ALPHA}
"""The converged forcing's increment (``CouplingParameters.increment``) and the ``cap`` of
``ImmersedBoundary.add_forcing`` it is: ``full`` removes the whole slip at every forced node,
f_inc = (U_d − ũ)/Δt_k; ``alpha`` keeps eq. (3)'s leading α, f_inc = α (U_d − ũ)/Δt_k;
``capped`` uses min(1, α/α_cap). All have the fixed point ũ = U_d. ``full`` reaches it within
a few substeps but its free dense bed blows up (``stability_kicked_bed``); ``alpha`` is stable
there, but a node at α ≪ 1 approaches its target at the rate α per substep, so a steady array
takes tens of viscous times (``ibm_converged_time_step``), and a light free grain (r = 1)
spins up; ``capped`` is slow only in the outermost shell (docs/ibm.md "The converged
forcing")."""

MASS_SOURCES = ("forced_cells", "enclosed_fluid")
"""Which cells keep the divergence the converged forcing's targets give them
(``CouplingParameters.mass_source``): ``forced_cells``, the cells all six of whose faces are
forced, each less their mean; ``enclosed_fluid``, every cell the forced faces cut off from the
largest body of fluid (grain insides and closed pores), whole, the fluid elsewhere taking the
sum back. Only the second makes the targets of a dense bed compatible with a divergence-free
fluid: with the first, the carried force and the pore pressure of a held bed grow linearly
(docs/ibm.md "The converged forcing")."""

STRESSLET_INNER = ("stress", "pressure")
"""What of the stress in a grain's α-weighted region its reported stresslet integrates
(``CouplingParameters.stresslet_inner``): ``stress``, ∫α_p σ dv with σ's viscous part (the
volume form of docs/ibm.md as derived); ``pressure``, −∫α_p p dv I only, the sharp-interface
limit where the fluid inside a grain moves rigidly (no strain): the viscous part is the strain
of the diffuse shell, an O(Δx) excess over the stresslet the flow carries
(``ibm_flow_stresslet``)."""


@dataclass(frozen=True)
class CouplingParameters:
    """Numerical parameters of the coupling (config section ``[ibm]``)."""

    thickness: float = 1.3
    """Δ_α in grid cells (the paper: 1.3)."""
    forcing_subloops: int = 2
    lubrication: bool = False
    lubrication_roughness: float = 4e-4
    lubrication_cutoff: float = 0.0
    """δ_c (cells) of the resolved-gap lubrication correction (docs/ibm.md); 0 = the paper's D1."""
    max_overlap: float = 0.1
    """Largest grain overlap (fraction of the mean diameter) before the run is stopped."""
    subloop_projection: bool = False
    """End every forcing subloop but the last with a projection (``FluidModel.project_subloop``):
    the next subloop forces the divergence-free field, so the imposed motion survives the
    substep (docs/coupling.md "Stability"). False = the paper's subloop (forcing and
    Crank–Nicolson only)."""
    markers_every_substep: bool = True
    """Rebuild markers at every RK substep (default) or once per fluid step (faster; the markers
    then lag the grains by up to their displacement over the step, <= CFL·Δx)."""
    radius_shift: float = 0.0
    """Optional hydrodynamic-radius correction: the α_IBM profile is centred on R + shift·Δx
    (0 = the paper's method; the calibrated value is ``CALIBRATED_RADIUS_SHIFT``)."""
    virtual_mass: float = VIRTUAL_MASS_COEFFICIENT
    """C_v of the virtual-mass stabilisation (Schwarz, Kempe & Fröhlich 2015; docs/coupling.md
    "Stability"): the grains are integrated with m_p + C_v ρ_f V_p and the right-hand side gets
    C_v ρ_f V_p times the velocity change of the previous substep (``VirtualMass``).
    0 = the paper's explicit scheme."""

    hydro_virtual_mass: float = 0.0
    """C_h of the hydrodynamic virtual mass (``HydroVirtualMass``; docs/coupling.md
    "Stability"): the virtual mass of Schwarz, Kempe & Fröhlich applied to the hydrodynamic
    load alone, not to the contacts. 0 = off (the held load is the substep's own)."""

    relaxation: float = CONVERGED_RELAXATION
    """ω of the converged forcing: the fraction of the slip U_d − ũ one increment removes."""
    increment: str = "full"
    """The converged forcing's increment, ``full``, ``alpha`` or ``capped`` (``INCREMENTS``)."""
    mass_source: str = "forced_cells"
    """The converged forcing's cells that keep their divergence (``MASS_SOURCES``)."""
    forcing: str = "subloops"
    """``subloops``: the force rebuilt from zero every substep (``forcing_subloops``,
    ``subloop_projection``); ``converged``: the force carried from substep to substep and
    corrected by one increment of eq. (3) (docs/ibm.md "The converged forcing")."""
    stresslet_inner: str = "stress"
    """The inner stress of the reported stresslet (``STRESSLET_INNER``)."""

    def __post_init__(self) -> None:
        if self.forcing not in FORCING_SCHEMES:
            raise ConfigError(f"ibm.forcing = {self.forcing!r}: expected one of {', '.join(FORCING_SCHEMES)}")
        if self.increment not in INCREMENTS:
            raise ConfigError(f"ibm.increment = {self.increment!r}: expected one of {', '.join(INCREMENTS)}")
        if self.stresslet_inner not in STRESSLET_INNER:
            raise ConfigError(f"ibm.stresslet_inner = {self.stresslet_inner!r}: expected one of "
                              f"{', '.join(STRESSLET_INNER)}")
        if self.mass_source not in MASS_SOURCES:
            raise ConfigError(f"ibm.mass_source = {self.mass_source!r}: expected one of "
                              f"{', '.join(MASS_SOURCES)}")
        if not 0.0 < self.relaxation <= 1.0:
            raise ConfigError(f"ibm.relaxation = {self.relaxation!r}: expected 0 < ω <= 1")
        if not self.thickness > 0:
            raise ConfigError(f"ibm.thickness = {self.thickness!r}: expected a positive number of cells")
        if not self.lubrication_cutoff >= 0:
            raise ConfigError(f"lubrication cut-off {self.lubrication_cutoff!r}: expected >= 0 cells")
        if self.forcing_subloops < 1:
            raise ConfigError(f"ibm.forcing_subloops = {self.forcing_subloops!r}: expected >= 1")
        if not (self.virtual_mass >= 0 and math.isfinite(self.virtual_mass)):
            raise ConfigError(f"ibm.virtual_mass = {self.virtual_mass!r}: expected a number >= 0")
        if not (self.hydro_virtual_mass >= 0 and math.isfinite(self.hydro_virtual_mass)):
            raise ConfigError(f"ibm.hydro_virtual_mass = {self.hydro_virtual_mass!r}: expected a "
                              "number >= 0")


BEDLOAD_SCHEME = CouplingParameters(forcing_subloops=3, subloop_projection=True)
"""The coupling scheme of the bedload scene (``[ibm]`` defaults of ``bedload_couette``): three
forcing subloops, each but the last ended by a projection. The paper's scheme (two subloops,
no projection) is unstable in the dense bed at the scene's time steps (``stability_kicked_bed``,
docs/coupling.md "Stability"); this one is stable at every Δt of that map and is validated at
d/Δx = 10 by ``ibm_bedload_scheme``. The validation scenes keep the paper's scheme."""

CONVERGED_SCHEME = CouplingParameters(forcing="converged", forcing_subloops=1,
                                      radius_shift=-CONVERGED_RETRACTION)
"""The converged forcing as validated (docs/ibm.md "The converged forcing"): one increment of
eq. (3) and one projection per substep, the frozen retraction. The ``ibm_converged_*`` cases,
the stability maps' ``converged`` rows and ``bedload bench coupled`` run this form."""

ENCLOSED_SCHEME = replace(CONVERGED_SCHEME, mass_source="enclosed_fluid")
"""``CONVERGED_SCHEME`` with the ``enclosed_fluid`` mass source: the full increment with targets
a divergence-free fluid can meet (near walls and in held beds; docs/ibm.md "In the dense
bed")."""

CAPPED_SCHEME = replace(ENCLOSED_SCHEME, increment="capped")
"""The converged forcing in the form stable in the free dense bed: the ``capped`` increment and
the ``enclosed_fluid`` mass source (docs/ibm.md "The converged forcing"), otherwise as
``CONVERGED_SCHEME``."""


HYDRO_VIRTUAL_MASS_COEFFICIENT = 10.0
"""C_h of ``HYDRO_SCHEME``, chosen once on the demo bed (d/Δx = 5, r = 2.5) with the full
increment and the enclosed fluid: C_h = 1 and 2.5 leave the kicked layer ringing up, 5 and 10
damp it at Δt = 0.0025–0.01, and of those only 10 keeps the released bed's loads within the
map's criterion over 2/Γ̇ (docs/notes/2026-12-21-hydro-virtual-mass.md). β = C_h/(r + C_h) is
0.8 at r = 2.5. Larger values hold the load longer and brought a mode inside the bed on
sooner in a long demo run, which went unstable with 10 too (decision 77)."""

HYDRO_SCHEME = replace(ENCLOSED_SCHEME, hydro_virtual_mass=HYDRO_VIRTUAL_MASS_COEFFICIENT)
"""The converged forcing with the full increment, the ``enclosed_fluid`` mass source and the
hydrodynamic virtual mass (``HydroVirtualMass``): every node takes its whole slip, the grains
hold their load relaxed (docs/coupling.md "Stability"). Stable on the short maps (the dense
beds, rising grains from r = 0.3), not over a long sheared run (decision 77)."""


CAPPED_HYDRO_SCHEME = replace(CAPPED_SCHEME, hydro_virtual_mass=HYDRO_VIRTUAL_MASS_COEFFICIENT)
"""``CAPPED_SCHEME`` with the hydrodynamic virtual mass of ``HYDRO_SCHEME``: the form that ran the
demo bed to t = 300/Γ̇, where each of the two alone went unstable (decision 77)."""


STABILITY_LIMITS = {"density_ratio_min": 0.3, "cfl_max": 1.0, "dt_dem_over_tcol_max": 1.0,
                    "thickness_min": 0.0, "density_ratio_min_iterated": 1.0}
"""Limits outside which the coupling is known to be unstable (docs/stability.md, generated from
the ``stability_*`` validation cases); ``check_stability`` refuses such configurations.
``density_ratio_min_iterated`` is that of the schemes that iterate the forcing with
projections or carry it (the subloop projection, the converged forcing): in
``stability_scheme_map`` they blow up for every rising grain tried (r = 0.3, 0.5) and hold from
r = 1, except the converged forcing with the hydrodynamic virtual mass of ``HYDRO_SCHEME`` (or
more), which the same map shows stable from r = 0.3, its lowest density ratio."""


def density_ratio_min(params: CouplingParameters) -> float:
    """The smallest density ratio ``check_stability`` accepts with the scheme ``params``."""
    relaxed = (params.forcing == "converged"
               and params.hydro_virtual_mass >= HYDRO_VIRTUAL_MASS_COEFFICIENT)
    iterated = (params.subloop_projection or params.forcing == "converged") and not relaxed
    return STABILITY_LIMITS["density_ratio_min_iterated" if iterated else "density_ratio_min"]


def check_stability(density_ratio: float, cfl: float, dt_dem_over_tcol: float, thickness: float,
                    params: CouplingParameters | None = None) -> None:
    """Raise ``ConfigError`` for a configuration in a known-unstable region (``STABILITY_LIMITS``)
    of the scheme ``params`` (default: the paper's)."""
    lim = STABILITY_LIMITS
    minimum = density_ratio_min(params if params is not None else CouplingParameters())
    if density_ratio < minimum:
        raise ConfigError(f"density ratio {density_ratio:g} < {minimum:g}: the explicit IBM-DEM "
                          "coupling is unstable there with this scheme (docs/stability.md)")
    if cfl > lim["cfl_max"]:
        raise ConfigError(f"run.cfl = {cfl:g} > {lim['cfl_max']:g}: unstable (docs/stability.md)")
    if dt_dem_over_tcol > lim["dt_dem_over_tcol_max"]:
        raise ConfigError(f"Δt_DEM/t_col = {dt_dem_over_tcol:g} > {lim['dt_dem_over_tcol_max']:g}: "
                          "contacts are not resolved (docs/stability.md)")
    if thickness < lim["thickness_min"]:
        raise ConfigError(f"ibm thickness {thickness:g} Δx < {lim['thickness_min']:g} Δx: unstable "
                          "(docs/stability.md)")


IBM_REACH_CELLS = 3
"""How far (in Δx) above a grain's surface the IBM reads or forces the fluid: the transition
layer (Δ_α/2 = 0.65 Δx at the default width 1.3), the retraction and the interpolation stencil's
cell, rounded up."""


def staggered_node_sets(grid: Grid) -> tuple[tuple[NodeSet, NodeSet, NodeSet], NodeSet]:
    """The IBM node sets of the u, v, w arrays and of the cell centres of ``bedload.grid``.

    Face I of an axis sits at (I − 1)Δx, a centre at (I − ½)Δx: ghost offset 1 everywhere; a
    walled axis has n + 1 faces (the two walls included), a periodic one n.
    """
    def node_set(component: int | None) -> NodeSet:
        offset = tuple(0.0 if a == component else 0.5 for a in range(3))
        count = tuple(
            n + 1 if (a == component and not grid.periodic[a]) else n for a, n in enumerate(grid.cells)
        )
        return NodeSet(grid.dx, offset, count, tuple(grid.periodic), (1, 1, 1))

    return (node_set(0), node_set(1), node_set(2)), node_set(None)


class CoupledModel:
    """Fluid + immersed grains + DEM advanced in one loop (implements ``bedload.simulation.Model``).

    ``fluid`` must be built without gravity; ``dem`` with
    the reduced gravity (``reduced_gravity``). ``gravity`` (the true g) only serves the
    hydrostatic part of the stresslet, referred to ``hydrostatic_reference`` (a point where the
    hydrostatic pressure is zero, e.g. on the top wall). Configurations in a known-unstable
    region are refused (``check_stability``) unless ``refuse_unstable`` is False (the stability
    map's own runs).
    """

    def __init__(
        self,
        fluid: FluidModel,
        dem: DemSystem,
        params: CouplingParameters = CouplingParameters(),
        gravity: tuple[float, float, float] = (0.0, 0.0, 0.0),
        hydrostatic_reference: tuple[float, float, float] = (0.0, 0.0, 0.0),
        refuse_unstable: bool = True,
    ):
        self.fluid, self.dem, self.params = fluid, dem, params
        if refuse_unstable:
            p = dem.particles
            free = p.kind == FREE
            ratios = p.mass[free] / (fluid.density * np.pi / 6.0 * p.diameter[free] ** 3)
            check_stability(float(ratios.min()) if free.any() else 1.0, fluid.cfl,
                            dem.dt_dem / dem.law.t_col, params.thickness, params)
        self.gravity = np.asarray(gravity, dtype=np.float64)
        self.hydrostatic_reference = np.asarray(hydrostatic_reference, dtype=np.float64)
        grid = fluid.grid
        velocity_nodes, centre_nodes = staggered_node_sets(grid)
        self.ibm = ImmersedBoundary(velocity_nodes, centre_nodes, (grid.shape,) * 4,
                                    params.thickness * grid.dx)
        self.lubrication = None
        if params.lubrication:
            walls = None if grid.periodic[1] else (0.0, grid.box[1])
            cutoff = params.lubrication_cutoff * grid.dx if params.lubrication_cutoff > 0 else None
            self.lubrication = Lubrication(fluid.viscosity, params.lubrication_roughness, grid.box,
                                           tuple(grid.periodic), walls, cutoff)
            radii = dem.particles.radius
            self._lubrication_pairs = CandidatePairs(
                self.lubrication.reach(radii), PAIR_SKIN * 2.0 * float(np.max(radii)), grid.box,
                tuple(grid.periodic))
        count = dem.particles.n
        self.loads = HydroLoads.zeros(count)
        self._virtual = VirtualMass(dem, params.virtual_mass * fluid.density)
        self._hydro_virtual = HydroVirtualMass(dem, params.hydro_virtual_mass * fluid.density)
        self._forcing_moment = np.zeros((count, 3, 3))
        self._rate_moment = np.zeros((count, 3, 3))
        self._force = [grid.zeros() for _ in range(3)]
        self._increment = [grid.zeros() for _ in range(3)] if params.forcing == "converged" else None
        self.timers = Timers()
        """Wall time of the loop's pieces (``bedload.timers``; ``bedload bench coupled``)."""
        self.grains_held = False
        """True while every grain is held fixed (the initialisation's fixed-bed phase): the DEM
        subcycles then only advance the DEM clock, since no contact can move a fixed grain."""
        self.time = fluid.time
        self.iteration = fluid.iteration
        self.place_markers()

    # ------------------------------------------------------------------ the time loop
    def time_step(self, dt: float) -> None:
        fluid, p, timed = self.fluid, self.dem.particles, self.timers
        step_loads = HydroLoads.zeros(p.n)
        fluid.begin_step()
        after = None
        for k in range(3):
            sub_dt = fluid.substep_dt(k, dt)
            if k > 0 and self.params.markers_every_substep:
                with timed("markers"):
                    self.place_markers()                                 # 1. markers
                after = None
            # with the markers unmoved, the last substep's end moments are this one's start
            with timed("loads"):
                before = after if after is not None else self.ibm.field_moments(fluid.velocity)
            sums = ForcingSums.zeros(p.n)
            if self.params.forcing == "converged":
                self._converged_substep(k, dt, sub_dt, sums)
                with timed("loads"):
                    after = self.ibm.field_moments(fluid.velocity)
                    loads = self._hydro_virtual.relax(self._substep_loads(before, after, sums, sub_dt))
                with timed("dem"):
                    self._subcycle(sub_dt, self._virtual.drive(loads, sub_dt))
                self._accumulate(step_loads, loads, sub_dt / dt)
                continue
            with timed("predictor"):
                rhs, u_tilde = fluid.explicit_rhs_and_predictor(k, dt)   # 2. predictor
            for loop in range(self.params.forcing_subloops):             # 3. forcing subloops
                with timed("forcing"):
                    self.ibm.add_forcing(u_tilde, p.velocity, p.omega, sub_dt, self._force, sums)
                last = loop + 1 == self.params.forcing_subloops
                # the last solve leaves the force zero for the next substep; its ũ has the
                # wall faces the forcing reads filled (FluidModel's ghost guarantees)
                with timed("viscous_solves"):
                    u_tilde = fluid.viscous_solve(rhs, k, dt, self._force, clear_force=last)
                if self.params.subloop_projection and not last:
                    with timed("projections"):
                        fluid.project_subloop(u_tilde, rhs, k, dt)
            with timed("projections"):
                fluid.project(u_tilde, k, dt)                            # 4. projection
            with timed("loads"):
                after = self.ibm.field_moments(fluid.velocity)
                loads = self._hydro_virtual.relax(                       # 5. eqs. (6)-(7)
                    self._substep_loads(before, after, sums, sub_dt))
            with timed("dem"):
                self._subcycle(sub_dt, self._virtual.drive(loads, sub_dt))  # 6. DEM subcycles
            self._accumulate(step_loads, loads, sub_dt / dt)
        fluid.end_step(dt)
        self.time, self.iteration = fluid.time, fluid.iteration
        self.loads = step_loads
        with timed("markers"):
            self.place_markers()  # between steps the markers always sit at the grains' positions

    # ------------------------------------------------------------------ pieces of the loop
    def place_markers(self) -> None:
        """Markers, α and forcing factors of every grain at its current position."""
        p = self.dem.particles
        moved = self.ibm.place(p.position, p.radius + self.params.radius_shift * self.fluid.grid.dx)
        if moved and self.params.forcing == "converged":
            # the carried force stays where the grains still are (nodes they left lose it), and
            # the cells enclosed by forced faces keep the divergence the targets give them
            enclosed_fluid = self.params.mass_source == "enclosed_fluid"
            self.fluid.set_mass_source_cells(
                self.ibm.carry_force(self._force, self.fluid.grid, enclosed_fluid),
                "fluid" if enclosed_fluid else "cells")

    def _converged_substep(self, k: int, dt: float, sub_dt: float, sums: ForcingSums) -> None:
        """Fluid part of one substep of the converged forcing (docs/ibm.md): Crank–Nicolson
        with the carried force f_c; ``forcing_subloops`` increments f_inc of eq. (3), with or
        without its leading α (``increment``, ``INCREMENTS``), applied node by node (ũ += Δt_k f_inc, f_c += f_inc),
        each after the first preceded by a subloop projection; one projection, whose cells
        enclosed by forced faces keep the divergence of the constrained velocities (a mass
        source, ``FluidModel.set_mass_source_cells``). ``sums`` gets the substep's ∫f_c."""
        fluid, p, timed = self.fluid, self.dem.particles, self.timers
        with timed("predictor"):
            rhs = fluid.explicit_rhs(k, dt)
        with timed("forcing"):
            self.ibm.force_sums(self._force, sums)
        with timed("viscous_solves"):
            u_tilde = fluid.viscous_solve(rhs, k, dt, self._force)
        for loop in range(self.params.forcing_subloops):
            if loop > 0:
                with timed("projections"):
                    fluid.project_subloop(u_tilde, rhs, k, dt)
            with timed("forcing"):
                increment = self._increment
                # f_inc = ω [α] (U_d − ũ)/Δt_k: eq. (3) with Δt_k/ω, so that the sums match
                self.ibm.add_forcing(u_tilde, p.velocity, p.omega, sub_dt / self.params.relaxation,
                                     increment, sums, cap=INCREMENTS[self.params.increment])
                self.ibm.add_increment(increment, u_tilde, self._force, sub_dt)
        with timed("projections"):
            fluid.project(u_tilde, k, dt)

    def _substep_loads(self, before: FieldMoments, after: FieldMoments, sums: ForcingSums,
                       sub_dt: float) -> HydroLoads:
        rate = FieldMoments(
            (after.integral - before.integral) / sub_dt,
            (after.angular - before.angular) / sub_dt,
            (after.moment - before.moment) / sub_dt,
        )
        p = self.dem.particles
        return hydrodynamic_loads(self.fluid.density, p.radius, p.velocity, p.omega, sums, rate)

    def _subcycle(self, duration: float, drive: tuple[np.ndarray, np.ndarray]) -> None:
        """DEM subcycles over one substep with the held force and torque ``drive``."""
        dem = self.dem
        force, torque = drive
        self._virtual.begin_substep()
        if self.grains_held:
            dem.time = dem.time + duration
        elif self.lubrication is None:
            dem.advance(duration, force, torque)
        else:
            dem.advance_lubricated(duration, force, torque, self.lubrication,
                                   self._lubrication_pairs)
        self._virtual.end_substep()

    def _accumulate(self, step: HydroLoads, loads: HydroLoads, weight: float) -> None:
        """Step loads = substep loads weighted by α_k (Σ α_k = 1)."""
        step.force += weight * loads.force
        step.torque += weight * loads.torque
        step.stresslet += weight * loads.stresslet

    # ------------------------------------------------------------------ outputs
    def stresslets(self, inner: str | None = None) -> np.ndarray:
        """Fluid stresslet of every grain (P, 3, 3) at the end of the last step (docs/ibm.md),
        its inner stress ``inner`` (one of ``STRESSLET_INNER``; default the parameters')."""
        fluid, p = self.fluid, self.dem.particles
        inner = self.params.stresslet_inner if inner is None else inner
        viscosity = fluid.viscosity if inner == "stress" else 0.0
        stress = self.ibm.stress_integral(fluid.velocity, fluid.pressure, viscosity, fluid.density)
        volume = math.pi / 6.0 * p.diameter**3
        hydrostatic = fluid.density * (p.position - self.hydrostatic_reference) @ self.gravity
        return self.loads.stresslet + stress - (hydrostatic * volume)[:, None, None] * np.eye(3)

    # ------------------------------------------------------------------ Model protocol
    def stable_dt(self) -> float:
        """The fluid's limit, and no free grain reaching a CFL number above the target by the end
        of the step given its current velocity and acceleration ((|u| + |a|Δt) Δt <= CFL Δx;
        the fluid's own CFL does not see a grain about to accelerate from rest)."""
        fluid, p = self.fluid, self.dem.particles
        free = p.kind == FREE
        if not free.any():
            return fluid.stable_dt()
        reach = fluid.cfl * fluid.grid.dx
        speed = float(np.max(np.linalg.norm(p.velocity[free], axis=1)))
        accel = float(np.max(np.linalg.norm(p.acceleration[free], axis=1)))
        if accel > 0.0:
            grain = (math.sqrt(speed * speed + 4.0 * accel * reach) - speed) / (2.0 * accel)
        else:
            grain = reach / speed if speed > 0.0 else math.inf
        return min(fluid.stable_dt(), grain)

    def progress_fields(self) -> dict[str, float]:
        """What a progress line shows: advective CFL, largest overlap (d), grain flux q."""
        fluid = self.fluid
        return {"CFL": fluid.last_dt * sum(fluid.speeds()) / fluid.grid.dx,
                "overlap": self.dem.max_overlap(), "q": self.grain_flux()}

    def grain_flux(self) -> float:
        """q = Σ V_p u_px / (L_x L_z) over the mobile grains (the paper's Fig. 2)."""
        p, box = self.dem.particles, self.fluid.grid.box
        mobile = p.mobile.astype(bool)
        volume = math.pi / 6.0 * p.diameter[mobile] ** 3
        return float(np.sum(volume * p.velocity[mobile, 0]) / (box[0] * box[2]))

    def health(self) -> str | None:
        problem = self.fluid.health()
        if problem is not None:
            return problem
        p = self.dem.particles
        if not (np.all(np.isfinite(p.position)) and np.all(np.isfinite(p.velocity))):
            return "particle state is not finite (NaN/inf): the coupling was unstable"
        overlap = self.dem.max_overlap()
        if overlap > self.params.max_overlap:
            return (f"grain overlap {overlap:.3g} d exceeds {self.params.max_overlap:g} d: "
                    "contacts too soft for the impact velocities (reduce t_col)")
        return self._uniform_grid_problem()

    def _uniform_grid_problem(self) -> str | None:
        """On a grid stretched in y: a grain whose forcing reaches above the cells with
        Δy = Δx (the IBM's markers and kernels assume them)."""
        grid = self.fluid.grid
        if not grid.stretched:
            return None
        p = self.dem.particles
        reach = float(np.max(p.position[:, 1] + 0.5 * p.diameter)) + IBM_REACH_CELLS * grid.dx
        if reach <= grid.uniform_top:
            return None
        return (f"a grain's forcing reaches y = {reach:.4g}, above the uniform part of the grid "
                f"(Δy = Δx up to y = {grid.uniform_top:.4g}): raise [grid] y_uniform_above_bed")

    def state(self) -> dict[str, Any]:
        return {
            "fluid": self.fluid.state(),
            "dem": self.dem.state(),
            "loads": {"force": self.loads.force.copy(), "torque": self.loads.torque.copy(),
                      "stresslet": self.loads.stresslet.copy()},
            "virtual_mass": self._virtual.state(),
            **({"hydro_virtual_mass": self._hydro_virtual.state()}
               if self._hydro_virtual.enabled else {}),
            **({"carried_force": [f.copy() for f in self._force]}
               if self.params.forcing == "converged" else {}),
        }

    def load_state(self, state: dict[str, Any]) -> None:
        self.fluid.load_state(state["fluid"])
        self.dem.load_state(state["dem"])
        self.loads = HydroLoads(np.array(state["loads"]["force"]), np.array(state["loads"]["torque"]),
                                np.array(state["loads"]["stresslet"]))
        self._virtual.load_state(state.get("virtual_mass"))
        self._hydro_virtual.load_state(state.get("hydro_virtual_mass"))
        if self.params.forcing == "converged":
            carried = state.get("carried_force")
            for c in range(3):
                self._force[c][...] = 0.0 if carried is None else np.asarray(carried[c])
        self.time, self.iteration = self.fluid.time, self.fluid.iteration
        self.place_markers()

    SERIES = ("q", "kinetic_energy", "particle_kinetic_energy", "particle_rotational_energy",
              "dt", "cfl", "max_overlap", "max_divergence")

    def diagnostics(self) -> dict[str, float]:
        """Time-series values (q from ``grain_flux``)."""
        out = {k: v for k, v in self.fluid.diagnostics().items() if k in self.SERIES}
        kt, kr = self.dem.kinetic_energy()
        out.update(q=self.grain_flux(), particle_kinetic_energy=kt, particle_rotational_energy=kr,
                   max_overlap=self.dem.max_overlap())
        return out

    def snapshot_layout(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """(per-snapshot datasets, ragged contact columns) of the run file (docs/hdf5.md)."""
        return grain_and_plane_layout(self.dem.particles.n, self.fluid.grid.cells[1])

    def static(self) -> dict[str, np.ndarray]:
        p, grid = self.dem.particles, self.fluid.grid
        planes = {"planes/y": grid.coordinates(None, 1)[1 : grid.cells[1] + 1]}
        if grid.stretched:  # the planes' own cells, for the upscaling's filter
            planes["planes/y_faces"] = grid.y_face_heights
        return {"particles/diameter": p.diameter.copy(), "particles/mobile": p.mobile, **planes}

    def total_pressure(self) -> np.ndarray:
        """ρ_f p plus the hydrostatic part referred to ``hydrostatic_reference`` (full array)."""
        fluid = self.fluid
        _, y, _ = fluid.grid.mesh(None)
        hydrostatic = fluid.density * (y - self.hydrostatic_reference[1]) * self.gravity[1]
        return fluid.density * fluid.pressure + hydrostatic

    def field_layout(self) -> dict[str, Any]:
        """The 3-D fields of the run file (``bedload.io.fields``)."""
        return field_layout(self.fluid.grid, with_alpha=True)

    def fields(self) -> dict[str, np.ndarray]:
        """Cell-centred velocity, total pressure and α_IBM now (``bedload.io.fields``)."""
        fluid = self.fluid
        return cell_fields(fluid.grid, fluid.velocity, self.total_pressure(), self.ibm.alpha[3])

    def snapshot(self) -> dict[str, np.ndarray]:
        """Particles (state, loads, stresslet, contact moment), contacts and the planes now."""
        fluid, p, grid = self.fluid, self.dem.particles, self.fluid.grid
        moment, contacts = self.dem.contact_moment()
        if self.lubrication is not None:  # forces between grains: in the particle stress too
            film_moment, film = pair_contacts(self.lubrication, p.position, p.velocity, p.radius,
                                              self._lubrication_pairs.pairs(p.position, p.radius))
            moment = moment + film_moment
            contacts = {k: np.concatenate([contacts[k], film[k]]) for k in contacts}
        planes = fluid_plane_means(grid, fluid.velocity, self.total_pressure(),
                                   fluid.viscosity, self.ibm.alpha[3])
        out = {
            "particles/position": p.position.copy(), "particles/velocity": p.velocity.copy(),
            "particles/omega": p.omega.copy(), "particles/force_hydro": self.loads.force.copy(),
            "particles/torque_hydro": self.loads.torque.copy(),
            "particles/stresslet": self.stresslets(), "particles/contact_moment": moment,
            "contacts/pairs": contacts["pairs"], "contacts/force": contacts["force"],
            "contacts/branch": contacts["branch"],
        }
        out.update({f"planes/{k}": v for k, v in planes.items()})
        return out


class VirtualMass:
    """The virtual-mass stabilisation of Schwarz, Kempe & Fröhlich (J. Comput. Phys. 292, 2015).

    The explicit coupling integrates m_p du_p/dt = F_h + F_c + F_g with F_h (eq. 6) computed
    from the fluid's response to the grain's own earlier velocity change: an explicit feedback
    that diverges once that response exceeds the grain's inertia (docs/coupling.md
    "Stability"). The stabilised grain equation over RK substep k is

        (m_p + m_v) Δu_p^k = ∫(F_h + F_c + F_g) dt + m_v Δu_p^{k−1},      m_v = C_v ρ_f V_p,
        (I_p + I_v) Δω_p^k = ∫(T_h + T_c) dt + I_v Δω_p^{k−1},            I_v = I_p m_v / m_p,

    Δu^{k−1}, Δω^{k−1} the velocity changes of the previous substep, the explicit estimate of
    the current ones. The added terms telescope: over a run they transfer m_v (Δu^first −
    Δu^last), so no momentum is created, and over one step they differ from m_v Δu by O(Δt²)
    (first order, as the coupling). The explicit gain of the fluid's response is divided by
    m_p + m_v, and the estimate's own feedback has gain m_v/(m_p + m_v) < 1. (An acceleration
    estimate Δu^{k−1}/Δt_{k−1} held over Δt_k instead multiplies that gain by the RK3 substep
    ratios Δt_k/Δt_{k−1}, up to 2.5: measured to leave the ten Cate sphere oscillating 20 %
    above its terminal velocity at C_v = 1.)

    The DEM integrates with the larger inertia (``DemSystem.set_virtual_mass``: contacts keep
    their t_col and restitution, gravity acts on m_p); this class supplies the held force
    m_v Δu^{k−1}/Δt_k and torque I_v Δω^{k−1}/Δt_k and keeps Δu^{k−1}, Δω^{k−1} (part of the
    checkpoint). They start at zero: a new model starts as if its grains had been held before
    (exact for a release from rest; with the DEM's acceleration as the start value instead the
    ten Cate E1 sphere was measured faster in its first steps: u = 0.57 u_∞ at t = 0.15 instead
    of 0.53, explicit scheme 0.49).
    ``rho_cv`` = C_v ρ_f; 0 switches it off (the paper's explicit scheme, bit for bit).
    """

    def __init__(self, dem: DemSystem, rho_cv: float):
        self.dem = dem
        p = dem.particles
        self.enabled = rho_cv > 0.0
        self.mass = rho_cv * p.volume()
        self.inertia = p.inertia * self.mass / p.mass
        if self.enabled:
            dem.set_virtual_mass(self.mass)
        self.velocity_change = np.zeros((p.n, 3))
        self.omega_change = np.zeros((p.n, 3))
        self._start: tuple[np.ndarray, np.ndarray] | None = None

    def drive(self, loads: HydroLoads, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Force and torque the DEM holds over a substep of length ``duration``:
        F_h + m_v Δu^{k−1}/Δt_k, T_h + I_v Δω^{k−1}/Δt_k."""
        if not self.enabled:
            return loads.force, loads.torque
        return (loads.force + self.mass[:, None] * self.velocity_change / duration,
                loads.torque + self.inertia[:, None] * self.omega_change / duration)

    def begin_substep(self) -> None:
        if self.enabled:
            p = self.dem.particles
            self._start = (p.velocity.copy(), p.omega.copy())

    def end_substep(self) -> None:
        """Δu, Δω of the free grains over the substep just done (zero for the others)."""
        if self._start is None:
            return
        p = self.dem.particles
        free = (p.kind == FREE)[:, None]
        velocity, omega = self._start
        self.velocity_change = np.where(free, p.velocity - velocity, 0.0)
        self.omega_change = np.where(free, p.omega - omega, 0.0)
        self._start = None

    def state(self) -> dict[str, np.ndarray]:
        return {"velocity_change": self.velocity_change.copy(),
                "omega_change": self.omega_change.copy()}

    def load_state(self, state: dict[str, Any] | None) -> None:
        """Restore Δu, Δω; a checkpoint written before the stabilisation existed has none:
        they restart from zero (a one-substep transient of at most m_v Δu)."""
        if state is None:
            self.velocity_change[:] = 0.0
            self.omega_change[:] = 0.0
        else:
            self.velocity_change = np.array(state["velocity_change"], dtype=np.float64)
            self.omega_change = np.array(state["omega_change"], dtype=np.float64)


class HydroVirtualMass:
    """The virtual mass of Schwarz, Kempe & Fröhlich (J. Comput. Phys. 292, 2015) applied to the
    hydrodynamic load alone (docs/coupling.md "Stability").

    ``VirtualMass`` puts m_v Δu^{k−1} on the right-hand side, Δu the grain's whole velocity
    change, contacts included; in a dense bed the contacts' share of Δu is fed back too. Here
    only the hydrodynamic load is stabilised: with m_h = C_h ρ_f V_p the held load over
    substep k is F̃^k of

        (m_p + m_h) F̃^k = m_p F^k + m_h F̃^{k−1},   F̃^k = (1 − β) F^k + β F̃^{k−1},

    β = m_h/(m_p + m_h) = C_h/(r + C_h), which is Schwarz's grain equation with the contacts and
    gravity taken out of the estimate (Δu_h = Δt F̃/m_p); the torque alike (I_h = I_p m_h/m_p
    gives the same β). If the fluid answers a grain's velocity change one substep later with a
    load of added mass C_a ρ_f V_p, the held load's factor per substep is β − (1 − β) C_a/r,
    inside (−1, 1) for every r once C_h > (C_a − r)/2. A steady load is unchanged and the lag
    is β/(1 − β) substeps, so the scheme stays first order in Δt. Fixed and prescribed grains
    keep their own load (nothing feeds back through them). F̃ starts as the first load (as if
    steady before) and is part of the checkpoint. ``rho_ch`` = C_h ρ_f; 0 switches it off.
    """

    def __init__(self, dem: DemSystem, rho_ch: float):
        self.dem = dem
        p = dem.particles
        self.enabled = rho_ch > 0.0
        hydro_mass = rho_ch * p.volume()
        self._weight = hydro_mass / (p.mass + hydro_mass)
        self.force: np.ndarray | None = None
        self.torque: np.ndarray | None = None

    def relax(self, loads: HydroLoads) -> HydroLoads:
        """The load the DEM holds over this substep (the stresslet passes unchanged)."""
        if not self.enabled:
            return loads
        if self.force is None or self.torque is None:
            self.force, self.torque = loads.force.copy(), loads.torque.copy()
        else:
            weight = np.where(self.dem.particles.kind == FREE, self._weight, 0.0)[:, None]
            self.force = weight * self.force + (1.0 - weight) * loads.force
            self.torque = weight * self.torque + (1.0 - weight) * loads.torque
        return HydroLoads(self.force.copy(), self.torque.copy(), loads.stresslet)

    def state(self) -> dict[str, np.ndarray]:
        return {} if self.force is None else {"force": self.force.copy(), "torque": self.torque.copy()}

    def load_state(self, state: dict[str, Any] | None) -> None:
        """Restore F̃, T̃; without them (a checkpoint of another scheme) the next load starts it."""
        if not state:
            self.force = self.torque = None
        else:
            self.force = np.array(state["force"], dtype=np.float64)
            self.torque = np.array(state["torque"], dtype=np.float64)


def grain_and_plane_layout(grains: int, planes: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """(per-snapshot datasets, ragged contact columns) of a run file of ``grains`` grains in a
    fluid of ``planes`` x–z planes: what ``bedload upscale`` reads (docs/hdf5.md)."""
    n, ny = grains, planes
    vec = ((n, 3), "f8")
    snapshots = {
        "particles/position": vec, "particles/velocity": vec, "particles/omega": vec,
        "particles/force_hydro": vec, "particles/torque_hydro": vec,
        "particles/stresslet": ((n, 3, 3), "f8"), "particles/contact_moment": ((n, 3, 3), "f8"),
        "planes/eps": ((ny,), "f8"), "planes/eps_u": ((ny, 3), "f8"),
        "planes/eps_uu": ((ny, 3, 3), "f8"), "planes/eps_p": ((ny,), "f8"),
        "planes/eps_tau": ((ny, 3, 3), "f8"),
    }
    ragged = {"contacts": {"pairs": ((2,), "i8"), "force": ((3,), "f8"), "branch": ((3,), "f8")}}
    return snapshots, ragged


def reduced_gravity(gravity: tuple[float, float, float], density_ratio: float) -> tuple[float, ...]:
    """(1 − ρ_f/ρ_p) g: the gravity the DEM integrates once buoyancy is taken out of the fluid."""
    return tuple((1.0 - 1.0 / density_ratio) * g for g in gravity)
