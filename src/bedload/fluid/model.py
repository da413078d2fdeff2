"""``FluidModel``: the incompressible Navier–Stokes state and its RK3/CN projection step (eqs. 1–2).

Units are the scene's own (d, 1/Γ̇, ρ_f for bedload scenes). The solver works with the
kinematic pressure ``p`` (pressure / ρ_f) and the kinematic viscosity ν = η_f/ρ_f.

Substep API (used as is by ``time_step`` and by the IBM coupling, docs/fluid.md)::

    rhs = model.explicit_rhs(k, dt)                 # everything explicit of substep k
    u_tilde = model.predict(rhs, k, dt)             # explicit predictor, no particles
    rhs, u_tilde = model.explicit_rhs_and_predictor(k, dt)   # the two above in one pass
    u_star = model.viscous_solve(rhs, k, dt, force) # implicit solve with α_kΔt·force added
    model.project(u_star, k, dt)                    # divergence-free u^k, p^k; model.velocity = u_star

``time_step(dt)`` runs the three substeps of the fluid alone; the IBM coupling
(``bedload.coupling``) assembles its own substep from these pieces.

Ghost layers are the model's own (docs/fluid.md "Array layout"). What it guarantees:

- ``velocity`` and ``pressure`` have every ghost layer filled from the boundary conditions
  after construction, ``set_velocity``, ``load_state`` and every projection (``correct`` fills
  them inside its kernel, the bits of ``operators.fill_velocity_ghosts`` and
  ``fill_scalar_ghosts``): their readers (the IBM, the writers, the diagnostics) read them as
  they are. Whoever writes into them directly fills them again.
- The u* of ``viscous_solve`` and the predictor of ``explicit_rhs_and_predictor`` have their
  wall faces filled (``operators.fill_wall_faces``): all that the IBM forcing and the
  divergence read past the unknowns, so a caller may change their unknowns (the forcing) and
  force or project them as they are; their other ghosts are stale until the projection.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numba
import numpy as np

from bedload.errors import ConfigError
from bedload.fluid import _kernels as K
from bedload.fluid import operators as ops
from bedload.fluid.stepper import (
    ALPHA,
    GAMMA,
    ZETA,
    Projection,
    ViscousSolver,
    check_scheme,
    implicit_axes,
    startup_dt_limit,
    unknown_bounds,
    viscous_dt_limit,
)
from bedload.grid import Grid

Field3 = list[np.ndarray]
BodyForceHook = Callable[["FluidModel", float], Sequence[Any] | None]


CFL_STOP = 1.7
"""Advective CFL number above which ``health`` stops a run: just below the RK3 limit √3."""


class FluidModel:
    """Incompressible fluid on a ``Grid`` (implements ``bedload.simulation.Model``).

    Parameters: ``viscosity`` η_f and ``density`` ρ_f; ``body_force`` a uniform acceleration
    (gravity, mean pressure gradient); ``body_force_hook(model, t)`` an optional space–time
    acceleration returning three per-component values (scalars or field-shaped arrays),
    evaluated at the middle of every substep; ``scheme`` the implicit directions
    (``bedload.fluid.stepper``); ``cfl`` the advective CFL target of ``stable_dt``, ``dt_max``
    its hard maximum; ``workers`` the threads of
    the transforms (default: numba's thread count, i.e. ``[run] threads``).
    """

    def __init__(
        self,
        grid: Grid,
        viscosity: float,
        density: float = 1.0,
        *,
        scheme: str = "all",
        cfl: float = 0.5,
        dt_max: float = math.inf,
        body_force: Sequence[float] = (0.0, 0.0, 0.0),
        body_force_hook: BodyForceHook | None = None,
        workers: int | None = None,
    ):
        if not (viscosity >= 0 and density > 0):
            raise ConfigError(f"fluid: viscosity {viscosity!r} must be >= 0 and density {density!r} > 0")
        check_scheme(grid, scheme)
        if workers is None:
            workers = numba.get_num_threads()
        self.grid = grid
        self.viscosity, self.density = float(viscosity), float(density)
        self.nu = self.viscosity / self.density
        self.scheme = scheme
        self.cfl, self.dt_max = float(cfl), float(dt_max)
        self.body_force = tuple(float(f) for f in body_force)
        self._body_force = np.array(self.body_force)
        self._cells = np.array(grid.cells, np.int64)
        self.body_force_hook = body_force_hook
        self.time = 0.0
        self.iteration = 0
        self.last_dt = math.nan
        self.velocity: Field3 = [grid.zeros() for _ in range(3)]
        self.pressure = grid.zeros()
        self._h = [grid.zeros() for _ in range(3)]
        self._h_old = [grid.zeros() for _ in range(3)]
        self._rhs = [grid.zeros() for _ in range(3)]
        self._spare = [grid.zeros() for _ in range(3)]
        self._predictor = [grid.zeros() for _ in range(3)]
        self._bounds = [unknown_bounds(grid, c) for c in range(3)]
        implicit = implicit_axes(scheme)
        self._nu_explicit = np.array([0.0 if imp else self.nu / grid.dx**2 for imp in implicit])
        self._implicit_mask = np.array([1.0 if imp else 0.0 for imp in implicit])
        self._viscous = ViscousSolver(grid, scheme, self.nu, workers)
        self._y = self._viscous.y_factors
        self._y_flux = self._y.flux if grid.stretched else None  # None: the kernel's uniform form
        self._projection = Projection(grid, workers)
        self._substep_start = 0.0
        ops.fill_velocity_ghosts(grid, self.velocity)

    # ----------------------------------------------------------------- initial state
    def set_velocity(self, functions: Sequence[Callable[[np.ndarray, np.ndarray, np.ndarray], Any]]) -> None:
        """Set ``u_c = functions[c](x, y, z)`` at each component's own staggered points."""
        for c, func in enumerate(functions):
            x, y, z = self.grid.mesh(c)
            self.velocity[c][...] = np.broadcast_to(func(x, y, z), self.grid.shape)
        ops.fill_velocity_ghosts(self.grid, self.velocity)

    # ----------------------------------------------------------------- substep API
    def substep_dt(self, k: int, dt: float) -> float:
        """α_kΔt, the length of substep ``k``."""
        return ALPHA[k] * dt

    def explicit_rhs(self, k: int, dt: float) -> Field3:
        """Right-hand side of the implicit problem of substep ``k`` (``stepper`` docstring):
        u + Δt(γH + ζH_old) − α_kΔt G p + α_kΔt f + (α_kΔtν/2) δ²_I u, without f_IBM.
        Returns model-owned arrays, valid until the next call."""
        return self._explicit_pass(k, dt, False)

    def explicit_rhs_and_predictor(self, k: int, dt: float) -> tuple[Field3, Field3]:
        """``explicit_rhs`` and its ``predict`` computed in the same pass over the cells (what the
        coupling's substep needs; the same values as the two calls). Of the predictor's ghosts
        only those of ``ops.fill_wall_faces`` are filled: the IBM forcing reads nothing else
        past the unknowns (the full fill of ``predict`` comes with the two calls)."""
        if self.body_force_hook is not None:  # its term is added after the pass: two calls
            rhs = self.explicit_rhs(k, dt)
            return rhs, self.predict(rhs, k, dt)
        rhs = self._explicit_pass(k, dt, True)
        ops.fill_wall_faces(self.grid, self._predictor)
        return rhs, list(self._predictor)

    def _explicit_pass(self, k: int, dt: float, with_predictor: bool) -> Field3:
        g, u = self.grid, self.velocity
        sub_dt = ALPHA[k] * dt
        cn = self._implicit_mask * self._viscous.coefficient(sub_dt)
        extra = None
        if self.body_force_hook is not None:
            extra = self.body_force_hook(self, self._substep_start + 0.5 * sub_dt)
        h_old = self._h_old if k > 0 else self._h  # ζ_1 = 0: any finite array will do
        self._viscous.new_substep()
        y = self._y
        K.explicit_terms(
            u=u[0], v=u[1], w=u[2], h_old=tuple(h_old), p=self.pressure, cells=self._cells,
            q=0.25 / g.dx, nu_dx2=self._nu_explicit, dt_gamma=dt * GAMMA[k], dt_zeta=dt * ZETA[k],
            adt_dx=sub_dt / g.dx, adt_force=sub_dt * self._body_force, cn=cn, h=tuple(self._h),
            out=tuple(self._rhs), pred=tuple(self._predictor), with_pred=with_predictor,
            y_flux=self._y_flux, y_above=y.above, y_centre=y.centre, y_below=y.below,
        )
        if extra is not None:
            for c in range(3):
                inner = g.interior_slices(c)
                self._rhs[c][inner] += sub_dt * np.broadcast_to(extra[c], g.shape)[inner]
        self._h, self._h_old = self._h_old, self._h
        return self._rhs

    def predict(self, rhs: Field3, k: int, dt: float) -> Field3:
        """Explicit predictor ũ = rhs + (α_kΔtν/2) δ²_I u^{k−1} (model-owned arrays, valid until
        the next call, ghosts filled)."""
        cn = self._implicit_mask * self._viscous.coefficient(ALPHA[k] * dt)
        out = self._predictor
        for c in range(3):
            lo, hi = self._bounds[c]
            K.add_laplacian(r=rhs[c], uc=self.velocity[c], lo=lo, hi=hi, coef=cn, out=out[c],
                            y_above=self._y.above[c], y_centre=self._y.centre[c], y_below=self._y.below[c])
        ops.fill_velocity_ghosts(self.grid, out)
        return list(out)

    def viscous_solve(self, rhs: Field3, k: int, dt: float, force: Field3 | None = None,
                      clear_force: bool = False) -> Field3:
        """u* from ``(1 − (α_kΔtν/2) δ²_I) u* = rhs + α_kΔt force`` (model-owned arrays, wall
        faces filled).
        ``clear_force``: leave ``force`` zero over the unknowns (a caller that builds the force
        anew every substep; in the `y` scheme the sweep does it while it reads the force)."""
        sub_dt = ALPHA[k] * dt
        u_star = [self._viscous.solve(rhs[c], c, sub_dt, self._spare[c], None if force is None else force[c],
                                      clear_force, self.velocity[c])
                  for c in range(3)]
        ops.fill_wall_faces(self.grid, u_star)
        return u_star

    def solve_pressure(self, u_star: Field3, k: int, dt: float) -> np.ndarray:
        """φ of ``D G φ = D u*/(α_kΔt)`` (first half of ``project``). ``u_star`` comes from
        ``viscous_solve`` (its unknowns possibly changed since): the divergence reads its wall
        faces as that left them; ``correct`` fills the ghosts of φ and all of ``u_star``'s."""
        return self._projection.solve_pressure(u_star, ALPHA[k] * dt)

    def correct(self, u_star: Field3, phi: np.ndarray, k: int, dt: float) -> None:
        """u^k = u* − α_kΔt G φ, p^k = p^{k−1} + φ; ``u_star`` becomes ``model.velocity``."""
        sub_dt = ALPHA[k] * dt
        self._projection.correct(u_star, self.pressure, phi, sub_dt)  # ghosts filled too
        # Recycle buffers: the old velocity takes the place of the array u* came from.
        for c in range(3):
            for pool in (self._spare, self._rhs, self._predictor):
                if u_star[c] is pool[c]:
                    pool[c] = self.velocity[c]
        self.velocity = list(u_star)
        self._substep_start += sub_dt

    def project_subloop(self, u_star: Field3, rhs: Field3, k: int, dt: float) -> None:
        """The projection that ends a forcing subloop other than the last (the coupling's
        ``subloop_projection``, docs/coupling.md): φ from D u*, then u* and ``rhs`` lose
        α_kΔt Gφ and p gains φ, so the next subloop forces the projected u* and solves
        Crank–Nicolson from the updated pressure; the substep's final projection adds its own
        φ (p^k = p^{k−1} + Σ φ). ``u_star`` stays the caller's array (ghosts filled)."""
        sub_dt = ALPHA[k] * dt
        phi = self.solve_pressure(u_star, k, dt)
        self._projection.correct(u_star, self.pressure, phi, sub_dt)  # ghosts filled too
        K.subtract_gradient(u=rhs[0], v=rhs[1], w=rhs[2], phi=phi, cells=self._cells,
                            coef=sub_dt / self.grid.dx, y_grad=self._y.flux[1])

    def set_mass_source_cells(self, cells: np.ndarray | None, balance: str = "cells") -> None:
        """Cells (flat indices into an array of ``grid.cells`` shape, ascending) the projections
        leave with the divergence u* has there instead of zero (a mass source: the converged
        IBM forcing's cells enclosed by forced faces); None restores the plain projection. The
        sum of those divergences is taken off them evenly (``balance`` = ``cells``: each keeps
        its divergence less their mean) or given back evenly to every other cell (``fluid``:
        each keeps the whole of it; the volume the targets create is removed from the fluid)."""
        if balance not in ("cells", "fluid"):
            raise ValueError(f"mass source balance {balance!r}: expected 'cells' or 'fluid'")
        self._projection.mass_source_cells = cells
        self._projection.mass_source_balance = balance

    def project(self, u_star: Field3, k: int, dt: float) -> None:
        """Make ``u_star`` (from ``viscous_solve``, ``solve_pressure``) divergence-free, update
        the pressure; it becomes ``model.velocity``, every ghost filled."""
        self.correct(u_star, self.solve_pressure(u_star, k, dt), k, dt)

    def substep(self, k: int, dt: float) -> None:
        """One RK3 substep: explicit terms, implicit solve, projection (the IBM coupling runs
        its own substep around these pieces, ``bedload.coupling``)."""
        self.project(self.viscous_solve(self.explicit_rhs(k, dt), k, dt), k, dt)

    # ----------------------------------------------------------------- Model protocol
    def time_step(self, dt: float) -> None:
        self.begin_step()
        for k in range(3):
            self.substep(k, dt)
        self.end_step(dt)

    def begin_step(self) -> None:
        """Start a step driven through the substep API (substep times count from ``time``)."""
        self._substep_start = self.time

    def end_step(self, dt: float) -> None:
        """Finish a step driven through the substep API."""
        self.time += dt
        self.iteration += 1
        self.last_dt = dt

    def speeds(self) -> tuple[float, float, float]:
        """max |u_c| over the unknowns of each component (NaN if any value is NaN)."""
        g, out = self.grid, []
        for c in range(3):
            lo, hi = self._bounds[c]
            speed = K.max_abs(self.velocity[c], lo, hi)
            walls = [abs(side[c]) for a in range(3) if not g.periodic[a] for side in g.wall_velocity[a]]
            out.append(max([speed, *walls]) if speed == speed else speed)
        return tuple(out)  # type: ignore[return-value]

    def stable_dt(self) -> float:
        """min(dt_max, CFL target · Δ / Σ_c max|u_c|, explicit viscous limit, start-up limit),
        Δ the smallest spacing (``Grid.min_spacing``: dx on a uniform grid and on the bedload
        box's stretched one, whose cells only grow above dx; conservative on any other)."""
        h = self.grid.min_spacing
        dt_adv = self.cfl * h / max(sum(self.speeds()), 1e-300)
        return min(self.dt_max, dt_adv, viscous_dt_limit(self.scheme, self.nu, h),
                   startup_dt_limit(self.scheme, self.nu, h, self.iteration))

    def health(self) -> str | None:
        speeds = self.speeds()
        if not all(math.isfinite(s) for s in speeds):
            return "fluid velocity is not finite (NaN/inf): the time step was unstable"
        if math.isfinite(self.last_dt):
            cfl = self.last_dt * sum(speeds) / self.grid.min_spacing
            if cfl > CFL_STOP:
                return (f"advective CFL number {cfl:.3g} exceeds {CFL_STOP:g} (the RK3 limit is √3): "
                        "the coupling or the time step was unstable")
        return None

    def divergence(self) -> np.ndarray:
        """∇_h·u at every cell (compact array)."""
        return ops.divergence(self.grid, self.velocity)

    def kinetic_energy(self) -> float:
        """Volume mean of ½|u|² (face values, each component over its unknowns, weighted by
        their control volumes on a stretched y)."""
        g = self.grid
        total = 0.0
        for c in range(3):
            inner = g.interior_slices(c)
            # the control-volume heights of the component's rows relative to dx: exactly 1 on a
            # uniform grid, which keeps the plain sum's bits
            height = (1.0 / self._y.flux[c][inner[1]])[None, :, None]
            total += float(np.sum(self.velocity[c][inner] ** 2 * height))
        return 0.5 * total / (g.n_cells * (g.box[1] / (g.cells[1] * g.dx)))

    def diagnostics(self) -> dict[str, float]:
        speeds = self.speeds()
        return {
            "kinetic_energy": self.kinetic_energy(),
            "max_divergence": float(np.max(np.abs(self.divergence()))),
            "cfl": self.last_dt * sum(speeds) / self.grid.min_spacing if math.isfinite(self.last_dt) else 0.0,
            "dt": self.last_dt,
            "max_speed": max(speeds),
        }

    def plane_means(self) -> dict[str, np.ndarray]:
        """x–z plane means at the cell-centre heights (``planes/*``; α = 0, fluid only)."""
        return ops.plane_means(self.grid, self.velocity, self.pressure, self.viscosity, self.density)

    def state(self) -> dict[str, Any]:
        return {
            "u": self.velocity[0].copy(),
            "v": self.velocity[1].copy(),
            "w": self.velocity[2].copy(),
            "p": self.pressure.copy(),
            "time": self.time,
            "iteration": self.iteration,
            "last_dt": self.last_dt,
            "scheme": self.scheme,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        if str(state["scheme"]) != self.scheme:
            raise ConfigError(
                f"checkpoint was written with fluid.viscous = {state['scheme']!r}, this run uses {self.scheme!r}"
            )
        for c, name in enumerate("uvw"):
            if np.shape(state[name]) != self.grid.shape:
                raise ConfigError(f"checkpoint field {name} has shape {np.shape(state[name])}, grid needs {self.grid.shape}")
            self.velocity[c][...] = state[name]
        self.pressure[...] = state["p"]
        self.time = float(state["time"])
        self.iteration = int(state["iteration"])
        self.last_dt = float(state["last_dt"])
        ops.fill_velocity_ghosts(self.grid, self.velocity)
        ops.fill_scalar_ghosts(self.grid, self.pressure)
