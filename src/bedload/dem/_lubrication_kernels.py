"""Numba kernels of the normal lubrication force of Appendix D, eq. (D1), and of DEM subcycles
with it re-evaluated every step (docs/ibm.md, "Lubrication"; ``bedload.dem.lubrication``).

The force is stiff (∝ 1/δ), so it cannot be held over a fluid substep as the hydrodynamic load
is: ``advance_lubricated`` evaluates it from the state at the start of every DEM step and holds
it, with the substep's load, as that step's external load (the Gear history shifted by the jump,
as ``DemSystem`` does for any new external load), all in one compiled call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bedload.dem import _kernels as K

STATUS_PAIRS_STALE = 2
"""``advance_lubricated`` stopped before a step: a grain moved more than half the candidate
pairs' skin since they were listed; list them again and call again."""


@njit(cache=True)
def _film_resistance(gap, roughness, cutoff, subtract):
    """1/(δ + η_e), less its value at the cut-off δ_c where ``subtract`` (eq. D1's gap factor)."""
    value = 1.0 / (gap + roughness)
    if subtract:
        value -= 1.0 / (cutoff + roughness)
    return value


@njit(cache=True, inline="always")
def _pair_law(positions, velocities, radii, i, j, viscosity, roughness, box, periodic, cutoff,
              subtract, d):
    """Eq. (D1) on grain i from grain j: (in range, magnitude along n, |d|), with d = x_j − x_i
    (minimum image on the periodic axes) written into ``d`` and n = d/|d|."""
    for a in range(3):
        d[a] = positions[j, a] - positions[i, a]
        if periodic[a]:
            d[a] -= box[a] * round(d[a] / box[a])
    dist = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    mean_r = 0.5 * (radii[i] + radii[j])
    gap = dist - radii[i] - radii[j]
    limit = cutoff if cutoff > 0.0 else 0.5 * mean_r
    if gap < 0.0 or gap > limit or dist == 0.0:
        return False, 0.0, dist
    reduced = radii[i] * radii[j] / (radii[i] + radii[j])
    approach = 0.0
    for a in range(3):
        approach += (velocities[i, a] - velocities[j, a]) * d[a] / dist
    magnitude = -6.0 * math.pi * viscosity * approach * reduced * reduced * _film_resistance(
        gap, roughness * mean_r, limit, subtract)
    return True, magnitude, dist


@njit(cache=True)
def lubrication_forces(positions, velocities, radii, pairs, viscosity, roughness, box, periodic,
                       cutoff, subtract, force):
    """Normal lubrication force of Appendix D, eq. (D1), added into ``force`` (P, 3).

    f_lub on i = −6π η (u_i·n − u_j·n) [1/(δ_n + η_e) − s/(δ_c + η_e)] (R_i R_j / (R_i + R_j))² n,
    n the unit vector from i to j, δ_n the surface gap, R = (R_i + R_j)/2, η_e = ``roughness`` · R
    (paper: 4e-4); active for 0 <= δ_n <= δ_c. The paper: δ_c = R/2 (``cutoff`` <= 0), s = 0.
    ``cutoff`` > 0 is an absolute δ_c; ``subtract`` (s = 1) removes the law's value at δ_c, the
    part a grid resolves above δ_c (docs/ibm.md). Equal and opposite on j. ``pairs`` (M, 2) lists
    the candidate pairs (e.g. the DEM neighbour list); periodic axes use the minimum image.

    positions, velocities (P, 3), radii (P,): the grains; viscosity η; box (3,) the period and
    periodic (3,) the periodic axes; force (P, 3) added into.
    """
    d = np.empty(3)  # one buffer for every pair: an allocation per pair costs more than the law
    for m in range(pairs.shape[0]):
        i, j = pairs[m, 0], pairs[m, 1]
        active, magnitude, dist = _pair_law(positions, velocities, radii, i, j, viscosity,
                                            roughness, box, periodic, cutoff, subtract, d)
        if not active:
            continue
        for a in range(3):
            f = magnitude * d[a] / dist
            force[i, a] += f
            force[j, a] -= f


@njit(cache=True)
def lubrication_pair_forces(positions, velocities, radii, pairs, viscosity, roughness, box,
                            periodic, cutoff, subtract, active, force, branch):
    """Eq. (D1) pair by pair over ``pairs`` (M, 2), as ``lubrication_forces`` sums it:
    ``active`` (M,) whether the pair is in the law's range, ``force`` (M, 3) the force on the
    first grain, ``branch`` (M, 3) x_j − x_i (minimum image)."""
    d = np.empty(3)
    for m in range(pairs.shape[0]):
        active[m], magnitude, dist = _pair_law(positions, velocities, radii, pairs[m, 0],
                                               pairs[m, 1], viscosity, roughness, box, periodic,
                                               cutoff, subtract, d)
        for a in range(3):
            branch[m, a] = d[a]
            force[m, a] = magnitude * d[a] / dist if active[m] else 0.0


@njit(cache=True)
def wall_lubrication_forces(positions, velocities, radii, axis, wall, side, viscosity, roughness,
                            cutoff, subtract, force):
    """Eq. (D1) between each sphere and the plane wall x_axis = ``wall`` (the limit R_j → ∞).

    ``side`` = +1 for a wall below the spheres (bottom), −1 above (top); the wall is at rest.
    f = −6π η (u·n) [1/(δ_n + η_e) − s/(δ_c + η_e)] R² n, n = −side e_axis the unit vector
    towards the wall, η_e = ``roughness`` · R, active for 0 <= δ_n <= δ_c; ``cutoff`` and
    ``subtract`` as in ``lubrication_forces`` (the paper: δ_c = R/2, s = 0).

    positions, velocities (P, 3), radii (P,): the grains; ``axis`` the wall normal; viscosity η;
    force (P, 3) added into.
    """
    for p in range(positions.shape[0]):
        gap = side * (positions[p, axis] - wall) - radii[p]
        limit = cutoff if cutoff > 0.0 else 0.5 * radii[p]
        if gap < 0.0 or gap > limit:
            continue
        approach = -side * velocities[p, axis]
        magnitude = -6.0 * math.pi * viscosity * approach * radii[p] ** 2 * _film_resistance(
            gap, roughness * radii[p], limit, subtract)
        force[p, axis] += -side * magnitude


@njit(cache=True)
def _pairs_stale(pos, listed_at, half_skin):
    """Whether a grain has moved more than ``half_skin`` since the candidate pairs were listed."""
    for i in range(pos.shape[0]):
        s = 0.0
        for a in range(3):
            s += (pos[i, a] - listed_at[i, a]) ** 2
        if s > half_skin * half_skin:
            return True
    return False


@njit(cache=True)
def advance_lubricated(pos, vel, acc, jrk, omg, omg1, omg2, radius, mass, inertia, kind,
                       force, torque, drive_force, held_force, ext_force, ext_torque, gravity,
                       virtual_mass, nb_i, nb_j, nb_mstar, nb_hist, nb_state, nb_count, ref_pos,
                       wall_y, wall_dir, wall_vel, wall_hist, wall_state, lx, lz, skin,
                       kn_per_mass, cn_per_mass, kt_ratio, mu, damping, dt_dem, duration,
                       predicted, clock, counters, pairs, listed_at, half_skin, viscosity,
                       roughness, box, periodic, cutoff, subtract, lub_walls, lub_sides, lub):
    """DEM steps over ``duration`` (steps of dt_dem, the last one shorter), the lubrication
    force re-evaluated before every step: external load of a step = ``drive_force`` (held over
    the call) + eq. (D1) at the step's starting state, −m_v g where a virtual mass is set.

    ``held_force`` (N, 3) is the external force of the last step (``DemSystem.external_force``),
    updated in place; a change shifts the free grains' accelerations by the jump / mass (the
    mass the integrator sees, ``mass``). ``ext_force`` and ``lub`` (N, 3) are work arrays.
    ``pairs`` (M, 2) the candidate pairs listed at ``listed_at`` (N, 3), valid while no grain
    has moved more than ``half_skin``; ``viscosity`` ... ``subtract`` as in
    ``lubrication_forces``; ``lub_walls``, ``lub_sides`` (W,) the walls' y and sides as in
    ``wall_lubrication_forces``. The DEM arguments are ``_kernels.advance``'s.
    Returns (time left, status): STATUS_OK with 0 left, STATUS_PAIRS_STALE (list the pairs
    again) or ``_kernels.STATUS_LIST_FULL`` (grow the lists and call again with
    ``predicted=True``: that step's load is set and its prediction made).
    """
    remaining = duration
    while remaining > 1e-9 * dt_dem:
        step = min(dt_dem, remaining)
        if not predicted:
            if _pairs_stale(pos, listed_at, half_skin):
                return remaining, STATUS_PAIRS_STALE
            lub[:] = 0.0
            lubrication_forces(positions=pos, velocities=vel, radii=radius, pairs=pairs,
                               viscosity=viscosity, roughness=roughness, box=box,
                               periodic=periodic, cutoff=cutoff, subtract=subtract, force=lub)
            for w in range(lub_walls.shape[0]):
                wall_lubrication_forces(positions=pos, velocities=vel, radii=radius, axis=1,
                                        wall=lub_walls[w], side=lub_sides[w],
                                        viscosity=viscosity, roughness=roughness,
                                        cutoff=cutoff, subtract=subtract, force=lub)
            for i in range(pos.shape[0]):
                for a in range(3):
                    new = drive_force[i, a] + lub[i, a]
                    if kind[i] == K.FREE and new != held_force[i, a]:
                        acc[i, a] += (new - held_force[i, a]) / mass[i]
                    held_force[i, a] = new
                    ext_force[i, a] = new - virtual_mass[i] * gravity[a]
        done, status = K.advance(
            pos=pos, vel=vel, acc=acc, jrk=jrk, omg=omg, omg1=omg1, omg2=omg2, radius=radius,
            mass=mass, inertia=inertia, kind=kind, force=force, torque=torque,
            ext_force=ext_force, ext_torque=ext_torque, gravity=gravity, nb_i=nb_i, nb_j=nb_j,
            nb_mstar=nb_mstar, nb_hist=nb_hist, nb_state=nb_state, nb_count=nb_count,
            ref_pos=ref_pos, wall_y=wall_y, wall_dir=wall_dir, wall_vel=wall_vel,
            wall_hist=wall_hist, wall_state=wall_state, lx=lx, lz=lz, skin=skin,
            kn_per_mass=kn_per_mass, cn_per_mass=cn_per_mass, kt_ratio=kt_ratio, mu=mu,
            damping=damping, dt=step, nsteps=1, predicted=predicted, clock=clock,
            counters=counters,
        )
        if status != K.STATUS_OK:
            return remaining, status
        predicted = False
        remaining -= step
    return 0.0, K.STATUS_OK
