"""Pieces of the RK3 / Crank–Nicolson projection step (Sec. II A): coefficients, the choice of
implicit directions, the implicit viscous solve and the pressure projection.

Substep k of length α_kΔt (Rai & Moin 1991), for each velocity component::

    u* − u^{k−1} = Δt(γ_k H^{k−1} + ζ_k H^{k−2}) − α_kΔt G p^{k−1} + α_kΔt (f + f_IBM)
                   + (α_kΔtν/2) L_I (u* + u^{k−1})                       (Crank–Nicolson)
    D G φ = D u* / (α_kΔt),   u^k = u* − α_kΔt G φ,   p^k = p^{k−1} + φ   (projection)

with γ = (8/15, 5/12, 3/4), ζ = (0, −17/60, −5/12), α = γ + ζ = (8/15, 2/15, 1/3). ``H`` holds
the advection and the viscous terms of the *explicit* directions; ``L_I`` the second
differences along the *implicit* directions. The incremental pressure form keeps the
projection error O(Δt²) in the velocity.

Which directions are implicit (``ViscousScheme``): the explicit viscous terms limit the step to
``ν Δt n_E / Δx² <= R_MAX`` (n_E = number of explicit directions; R_MAX = 0.5, i.e. an
eigenvalue −2 of the RK3 scheme, inside its real-axis limit −2.51); advection limits it to the
CFL target. Candidate schemes, cheapest first:

- ``explicit``: no viscous solve;
- ``y``: Crank–Nicolson along y only, a tridiagonal sweep per component in physical space
  (only when y is walled — the wall-normal direction, where the Couette shear lives);
- ``factored``: Crank–Nicolson in all directions, approximately factorised,
  ``(1 − cδ²_x)(1 − cδ²_y)(1 − cδ²_z) δu = r − (1 − cδ²) u^{k−1}`` with u* = u^{k−1} + δu
  (delta form: the factorisation error is c²δ²_aδ²_b δu = O(Δt³) per substep, so the scheme
  stays second order), one tridiagonal sweep per direction, periodic ones by Sherman–Morrison
  (only with periodic x and z and walls in y, the bedload box);
- ``all``: Crank–Nicolson in all directions, a direct transform Helmholtz solve per component
  (unconditionally stable and exact at any ν Δt/Δx², the paper's lowest Re_p needs it).

``choose_scheme`` picks the candidate with the smallest estimated wall time per simulated time
unit, ``COST[scheme] / Δt(scheme)``, where Δt(scheme) = min(dt_max, CFL·Δx/U, viscous limit)
for the scene's velocity scale U and COST is the measured relative cost of a step
(docs/fluid.md). A scene thus pays only for the implicit directions it needs.
"""

from __future__ import annotations

import math

import numpy as np

from bedload.errors import ConfigError
from bedload.fluid import _kernels as K
from bedload.fluid import operators as ops
from bedload.fluid.direct import END_CODE, PeriodicSweep, TransformSolver, TridiagonalY
from bedload.grid import Grid

GAMMA = (8.0 / 15.0, 5.0 / 12.0, 3.0 / 4.0)
ZETA = (0.0, -17.0 / 60.0, -5.0 / 12.0)
ALPHA = tuple(g + z for g, z in zip(GAMMA, ZETA, strict=True))

R_MAX = 0.5
SCHEMES = ("explicit", "y", "factored", "all")
# Relative wall time of one step on the 40×200×40 reference box, measured by
# `bedload bench fluid` (docs/fluid.md): base step = 1. `auto` chooses among these; `factored`
# is chosen by name (docs/decisions.md, 44 and 48).
COST = {"explicit": 1.0, "y": 1.4, "all": 3.1}


def implicit_axes(scheme: str) -> tuple[bool, bool, bool]:
    return {"explicit": (False,) * 3, "y": (False, True, False), "factored": (True,) * 3,
            "all": (True,) * 3}[scheme]


START_R = 0.5
"""ν Δt/Δx² of the first step of a run (or of a release) when some direction is implicit."""
START_GROWTH = 1.2
"""Growth of that limit per step: Crank–Nicolson is not L-stable, so a first step far beyond the
viscous scale leaves the stiff modes of an impulsive start ringing (a factor −(2r − 1)/(2r + 1)
per step); starting at r = ½, where the stiffest mode is damped at once, and growing by ×1.2
costs about 30 steps to reach r = 400 and resolves the start (tests/fluid/test_fluid.py, Couette
start-up at ν Δt/Δy² up to 400)."""


def startup_dt_limit(scheme: str, nu: float, dx: float, steps_done: int) -> float:
    """Δt allowed at step ``steps_done`` after a start when ``scheme`` has implicit
    directions (inf once the ramp exceeds every other limit, and for the explicit scheme)."""
    if not any(implicit_axes(scheme)) or nu == 0.0 or steps_done > 200:
        return math.inf
    return START_R * dx * dx / nu * START_GROWTH**steps_done


def viscous_dt_limit(scheme: str, nu: float, dx: float) -> float:
    """Largest Δt the explicit viscous directions of ``scheme`` allow (inf if none)."""
    n_explicit = 3 - sum(implicit_axes(scheme))
    if n_explicit == 0 or nu == 0.0:
        return math.inf
    return R_MAX * dx * dx / (nu * n_explicit)


def allowed_schemes(grid: Grid) -> tuple[str, ...]:
    return _allowed(grid.periodic)




def _allowed(periodic: tuple[bool, bool, bool], candidates: tuple[str, ...] = SCHEMES) -> tuple[str, ...]:
    return tuple(s for s in candidates if _problem(s, periodic) is None)


def _problem(scheme: str, periodic: tuple[bool, bool, bool]) -> str | None:
    """Why ``scheme`` cannot run on a grid with these periodic axes (None: it can)."""
    if scheme == "y" and periodic[1]:
        return "fluid.viscous = 'y' needs walls in y (a periodic y axis has no tridiagonal sweep)"
    if scheme == "factored" and (not periodic[0] or periodic[1] or not periodic[2]):
        return "fluid.viscous = 'factored' needs periodic x and z and walls in y"
    return None


def choose_scheme(grid: Grid, nu: float, velocity_scale: float, cfl: float, dt_max: float) -> str:
    """The scheme of least estimated cost per simulated time unit (see the module docstring;
    the grid's smallest spacing sets both limits, as in ``FluidModel.stable_dt``)."""
    return cheapest_scheme(grid.min_spacing, grid.periodic, nu, velocity_scale, cfl, dt_max)


def cheapest_scheme(dx: float, periodic: tuple[bool, bool, bool], nu: float, velocity_scale: float,
                    cfl: float, dt_max: float) -> str:
    """``choose_scheme`` from the spacing and the periodic axes alone (no grid needs to exist)."""
    dt_adv = cfl * dx / velocity_scale if velocity_scale > 0 else math.inf
    best, best_cost = "all", math.inf
    for scheme in _allowed(periodic, tuple(COST)):
        dt = min(dt_max, dt_adv, viscous_dt_limit(scheme, nu, dx))
        cost = COST[scheme] / dt
        if cost < best_cost * (1 - 1e-12):
            best, best_cost = scheme, cost
    return best


def check_scheme(grid: Grid, scheme: str) -> None:
    if scheme not in SCHEMES:
        raise ConfigError(f"fluid.viscous = {scheme!r}: expected 'auto' or one of {', '.join(SCHEMES)}")
    problem = _problem(scheme, grid.periodic)
    if problem is not None:
        raise ConfigError(problem)


def axis_kind(grid: Grid, component: int | None, axis: int) -> str:
    """Axis kind (``bedload.fluid.direct``) of a component's unknowns along ``axis``."""
    if grid.periodic[axis]:
        return "periodic"
    if component is None:
        return "neumann"
    return "dirichlet_face" if axis == component else "dirichlet_cell"


def unknown_bounds(grid: Grid, component: int | None) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` int arrays of ``Grid.interior`` for the kernels."""
    rng = grid.interior(component)
    return np.array([r[0] for r in rng], np.int64), np.array([r[1] for r in rng], np.int64)


class ViscousSolver:
    """Solves ``(1 − (α_kΔtν/2Δx²) δ²_I) u* = r`` for each component (``δ²_I``: implicit axes,
    δ²_y with the y factors of a stretched grid), moving the moving-wall mirror values to the
    right-hand side."""

    def __init__(self, grid: Grid, scheme: str, nu: float, workers: int):
        self.grid, self.scheme, self.nu = grid, scheme, nu
        self.implicit = implicit_axes(scheme)
        self.bounds = [unknown_bounds(grid, c) for c in range(3)]
        self.y_factors = ops.y_factors(grid)
        self._y_rows = [ops.y_rows(grid, c) for c in range(3)]
        self.sweeps = None
        if scheme in ("y", "factored"):
            self.sweeps = [
                TridiagonalY(np.zeros(1), np.zeros(1), int(hi[1] - lo[1]), END_CODE[axis_kind(grid, c, 1)], False,
                             *self._y_rows[c])
                for c, (lo, hi) in enumerate(self.bounds)
            ]
        self.periodic_sweeps = None
        self._base_buffers: list[np.ndarray] = []
        self._base_key: list[tuple[int, float] | None] = [None, None, None]
        if scheme == "factored":
            self.periodic_sweeps = [(PeriodicSweep(0, int(hi[0] - lo[0])), PeriodicSweep(2, int(hi[2] - lo[2])))
                                    for lo, hi in self.bounds]
            self._base_buffers = [grid.zeros() for _ in range(3)]
        self.direct = None
        if scheme == "all":
            self.direct = [
                TransformSolver(grid.cells, [axis_kind(grid, c, a) for a in range(3)], workers, self._y_rows[c])
                for c in range(3)
            ]

    def coefficient(self, sub_dt: float) -> float:
        return 0.5 * sub_dt * self.nu / self.grid.dx**2

    def solve(self, rhs: np.ndarray, component: int, sub_dt: float, out: np.ndarray,
              force: np.ndarray | None = None, clear_force: bool = False,
              base: np.ndarray | None = None) -> np.ndarray:
        """u* of ``component`` from ``rhs + sub_dt · force`` (full field arrays, not modified;
        no ``force``: ``rhs`` alone). ``clear_force``: ``force`` is zero over the unknowns
        afterwards (the `y` sweep zeroes it as it reads it, the other schemes after the solve).
        ``base``: u^{k−1} with its ghosts filled, the origin of the factorised scheme's delta
        form (that scheme needs it; ``out`` must not be it).

        Returns ``out`` holding u* — or ``rhs`` itself for the explicit scheme without a force,
        where u* = rhs."""
        g, c = self.grid, component
        if self.scheme == "explicit":
            if force is None:
                return rhs
            np.multiply(force, sub_dt, out=out)
            out += rhs
            self._clear(force, c, clear_force)
            return out
        coef = self.coefficient(sub_dt)
        if self.scheme == "y":
            b_lo, b_hi = (0.0, 0.0) if c == 1 else (2.0 * coef * self._wall_weight(c, 1, 0) * g.wall_velocity[1][0][c],
                                                    2.0 * coef * self._wall_weight(c, 1, 1) * g.wall_velocity[1][1][c])
            self.sweeps[c].solve(rhs, out, 1.0, coef, *self.bounds[c], b_lo, b_hi, force, sub_dt, clear_force)
            return out
        if self.scheme == "factored":
            return self._solve_factored(rhs, c, sub_dt, coef, out, force, clear_force, base)
        inner = g.interior_slices(c)
        if force is None:
            r = rhs[inner].copy()
        else:
            r = np.multiply(force[inner], sub_dt)
            r += rhs[inner]
            self._clear(force, c, clear_force)
        self._add_wall_terms(r, c, coef)
        self.direct[c].solve(r, 1.0, coef, out=out[inner])
        return out

    def _solve_factored(self, rhs: np.ndarray, c: int, sub_dt: float, coef: float, out: np.ndarray,
                        force: np.ndarray | None, clear_force: bool, base: np.ndarray | None) -> np.ndarray:
        """The delta form: δu from the residual at u^{k−1} through the x, y and z sweeps (zero
        wall values: the walls' own values are in the residual), u* = u^{k−1} + δu. The
        residual's stencil part (``cn_base_terms``) is evaluated once per substep and summed
        into the x sweep with the right-hand side and the force; the y and z sweeps run slab
        by slab (``factored_yz_sweeps``)."""
        if base is None or base is out:
            raise ValueError("the factored scheme solves from u^{k-1}: pass base, distinct from out")
        lo, hi = self.bounds[c]
        shift = self._base_terms(c, base, coef)
        sweep_x, sweep_z = self.periodic_sweeps[c]
        sweep_x.solve(out, coef, lo, hi, rhs=rhs, force=force, force_coef=sub_dt, shift=shift,
                      clear_force=clear_force)
        cp_y, inv_y, lower_y = self.sweeps[c].factors(1.0, coef)
        cp_z, inv_z, z, ratio, weight = sweep_z.factors(coef)
        K.factored_yz_sweeps(x=out, base=base, lo=lo, hi=hi, cp_y=cp_y[0, :, 0], inv_y=inv_y[0, :, 0],
                             lower_y=lower_y, cp_z=cp_z, inv_z=inv_z, off_z=-coef, z=z, ratio=ratio,
                             weight=weight)
        return out

    def new_substep(self) -> None:
        """u^{k−1} has changed (a new substep): the cached residual terms are stale."""
        self._base_key = [None, None, None]

    def _base_terms(self, c: int, base: np.ndarray, coef: float) -> np.ndarray:
        """``coef δ²u^{k−1} − u^{k−1}`` of component ``c``, computed on the substep's first
        solve and reused by its other forcing subloops (``new_substep`` invalidates it; a
        different array or coefficient recomputes it too)."""
        key = (id(base), coef)
        if self._base_key[c] != key:
            lo, hi = self.bounds[c]
            f = self.y_factors
            K.cn_base_terms(base=base, lo=lo, hi=hi, coef=coef, out=self._base_buffers[c], y_above=f.above[c],
                            y_centre=f.centre[c], y_below=f.below[c])
            self._base_key[c] = key
        return self._base_buffers[c]

    def _clear(self, force: np.ndarray, c: int, clear: bool) -> None:
        if clear:
            force[self.grid.interior_slices(c)] = 0.0

    def _wall_weight(self, c: int, axis: int, side: int) -> float:
        """The second difference's factor on the ghost of component ``c``'s first (side 0) or
        last (1) unknown along ``axis``: 1, or the y factor of that row on a stretched y."""
        if axis != 1:
            return 1.0
        below, above = self._y_rows[c]
        return float(below[0] if side == 0 else above[-1])

    def _add_wall_terms(self, r: np.ndarray, c: int, coef: float) -> None:
        """Mirror ghost ``2U_wall − u`` on a walled axis: its known ``2U_wall`` part goes to the
        right-hand side of the first and last unknowns (``r``: compact unknowns of ``c``)."""
        g = self.grid
        for a in range(3):
            if g.periodic[a] or a == c:
                continue
            lower, upper = g.wall_velocity[a]
            for side, (value, index) in enumerate(((lower[c], 0), (upper[c], -1))):
                if value != 0.0:
                    sl = [slice(None)] * 3
                    sl[a] = index
                    r[tuple(sl)] += 2.0 * coef * self._wall_weight(c, a, side) * value


class Projection:
    """Pressure projection: ``D G φ = D u*/(α_kΔt)`` solved directly, ``u −= α_kΔt G φ``."""

    def __init__(self, grid: Grid, workers: int):
        self.grid = grid
        self.poisson = TransformSolver(grid.cells, [axis_kind(grid, None, a) for a in range(3)], workers,
                                       ops.y_rows(grid, None))
        self._y_flux = ops.y_factors(grid).flux
        self._volumes = None
        """Cell volumes relative to dx³ (flat, as ``mass_source_cells`` indexes them) on a
        stretched y; None on a uniform one, whose cells are equal (the plain means keep its
        bits)."""
        if grid.stretched:
            heights = grid.y_cell_heights / grid.dx
            self._volumes = np.broadcast_to(heights[None, :, None], grid.cells).reshape(-1).copy()
        self.phi = grid.zeros()
        self._div = np.empty(grid.cells)
        self._cells = np.array(grid.cells, np.int64)
        self._ghosts = ops.ghost_rules(grid)
        self._top = ops.divergence_top(grid)
        self.mass_source_cells: np.ndarray | None = None
        """Cells (flat indices into ``grid.cells``, ascending) whose divergence the projection
        leaves as it is (``FluidModel.set_mass_source_cells``); None: every cell is made
        divergence-free."""
        self.mass_source_balance = "cells"
        """Where the sum of their divergences goes: taken off those cells evenly (``cells``) or
        given to the other cells evenly (``fluid``); volume-weighted sums and means on a
        stretched y, where the compatible right-hand side is the one of zero volume integral."""

    def solve_pressure(self, velocity: list[np.ndarray], sub_dt: float) -> np.ndarray:
        """φ (full array, ghosts not filled) from the divergence of ``velocity`` (its wall faces
        filled, ``operators.fill_wall_faces``)."""
        g = self.grid
        # −δ²φ = −Δx² D u*/(α_kΔt): the solver's (s − c δ²) form with s = 0, c = 1.
        K.divergence(u=velocity[0], v=velocity[1], w=velocity[2], scale=-g.dx / sub_dt,
                     out=self._div, top=self._top, y_flux=self._y_flux[0])
        if self.mass_source_cells is not None and self.mass_source_cells.size:
            # the (volume-weighted) sum of the right-hand side over the box must stay zero, as
            # the periodic/walled Poisson problem needs: those cells keep their divergence less
            # its mean, or keep it whole and the rest of the fluid takes their sum back
            inside, div, vol = self.mass_source_cells, self._div.reshape(-1), self._volumes
            if vol is None:
                source, inside_volume, rest_volume = div[inside].sum(), inside.size, div.size - inside.size
            else:
                source, inside_volume = np.dot(vol[inside], div[inside]), vol[inside].sum()
                rest_volume = vol.sum() - inside_volume
            if self.mass_source_balance == "cells":
                div[inside] = source / inside_volume
            else:
                div += source / rest_volume
                div[inside] = 0.0
        self.poisson.solve(self._div, 0.0, 1.0, out=self.phi[g.interior_slices(None)])
        return self.phi

    def correct(self, velocity: list[np.ndarray], pressure: np.ndarray, phi: np.ndarray, sub_dt: float) -> None:
        """u −= α_kΔt G φ and p += φ; fills the ghosts of φ (first), u and p inside the kernel
        (the values of ``operators.fill_velocity_ghosts`` and ``fill_scalar_ghosts``)."""
        modes, lower, upper = self._ghosts
        K.project_velocity(u=velocity[0], v=velocity[1], w=velocity[2], p=pressure, phi=phi,
                           cells=self._cells, coef=sub_dt / self.grid.dx, y_grad=self._y_flux[1], modes=modes,
                           lower=lower, upper=upper)
