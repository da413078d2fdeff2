"""Numba kernels of the soft-sphere DEM (paper Sec. II B, eqs. 4-5): one call, many steps.

Data layout (all float64 unless said; N particles, fixed and prescribed grains included):

    pos, vel, acc, jrk   (N,3)  Gear translation history x, dx/dt, d2x/dt2, d3x/dt3
    omg, omg1, omg2      (N,3)  Gear rotation history   w, dw/dt,  d2w/dt2
    radius, mass, inertia (N)   inertia = (2/5) m R^2 (solid sphere)
    kind (N, int8)              FIXED = 0, FREE = 1, PRESCRIBED = 2 (constant v, w)
    ext_force, ext_torque (N,3) held constant over the steps of one call (coupling hook)
    damping                     preparation-only velocity damping rate gamma (0 in every
                                physical run): -gamma m v and -gamma I w on free grains
    force, torque (N,3)         work arrays: total force/torque of the last evaluation

The Gear history is stored as *physical* time derivatives (not the Nordsieck vector
r_k = dt^k/k! d^k x/dt^k), so a step of any length dt' needs no conversion: storing physical
derivatives *is* the Nordsieck rescaling r_k -> (dt'/dt)^k r_k, done implicitly.

Pair geometry (grain i, grain j; a wall is a grain of infinite radius and mass):

         x_i ------ a_i ------> c <------ a_j ------ x_j      n = (x_j - x_i) / |x_j - x_i|
         |<------- R_i ------------->|                       delta = R_i + R_j - |x_j - x_i|
                          |<------------ R_j ------------|   a_i = R_i - delta/2, a_j = R_j - delta/2

The contact point c, the middle of the overlap, is common to both grains; forces act there.

Neighbour (Verlet) list, pairs stored once, sorted by (i, j), i < j:

    nb_i, nb_j (cap, int64)     pair indices;  nb_count[0] = number of pairs in use
    nb_mstar (cap)              the pair's reduced mass m* (``pair_mass``)
    nb_hist (cap,6)             tangential spring elongation xi of the pair (columns 0-2) and
                                the slip velocity of its last evaluation (3-5); zero when open
    nb_state (cap, int8)        OPEN = 0, STICK = 1, SLIDE = 2 after the last evaluation
    ref_pos (N,3)               positions when the list was built

A pair is listed when its surface gap is below ``skin`` at build time. The list is rebuilt
when d1 + d2 >= skin, where d1 >= d2 are the two largest displacements since the build
(predicted positions): two grains not listed were at least ``skin`` apart and must together
have moved at least that far to touch, so no contact can be missed. Rebuilding wraps the
periodic coordinates into [0, L) and transfers the spring history of every pair present in
both lists (sorted merge).

Walls are planes y = wall_y[w] with unit normal (0, wall_dir[w], 0) pointing into the domain
(+1: bottom wall, -1: top wall), moving tangentially at wall_vel[w]; the wall-spring history
is wall_hist (N, nw, 6) and wall_state (N, nw).

Periodic x (Lx > 0) and z (Lz > 0) use the minimum image (the box must be at least twice the
list cut-off, checked by the caller); y is never periodic.

Arguments. The kernels take the arrays above under these names, plus ``lx``, ``lz`` (the
periods), ``skin``, the contact law ``kn_per_mass``, ``cn_per_mass``, ``kt_ratio``, ``mu``
(``contacts.ContactLaw``) and ``dt``; ``mass`` and ``inertia`` are the integration mass and
inertia (the grains' own plus any virtual mass). Python calls them by keyword
(``system.DemSystem``, ``neighbours``), so two swapped arrays cannot pass silently; so do the
calls between kernels here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

FIXED = 0
FREE = 1
PRESCRIBED = 2

OPEN = 0
STICK = 1
SLIDE = 2
SEPARATING = 3  # returned (never stored) in the first step after a contact opened

# Gear corrector coefficients (documented in docs/dem.md): translation, second-order equation,
# four values (x, dt v, dt^2/2 a, dt^3/6 j): Gear (1971); Allen & Tildesley (1987), App. E.
GEAR_T0 = 1.0 / 6.0
GEAR_T1 = 5.0 / 6.0
GEAR_T3 = 1.0 / 3.0
# rotation, first-order equation, three values (w, dt w', dt^2/2 w''): same sources.
GEAR_R0 = 5.0 / 12.0
GEAR_R2 = 1.0 / 2.0

STATUS_OK = 0
STATUS_LIST_FULL = 1


@njit(cache=True, inline="always")
def _min_image(d: float, length: float) -> float:
    """Minimum image of a coordinate difference (period ``length``, 0: not periodic).

    Coordinates are wrapped into [0, L) at every list build and move less than the skin
    before the next, so one shift by L suffices (no division, no floor in the pair loop).
    """
    if length > 0.0:
        if d > 0.5 * length:
            return d - length
        if d < -0.5 * length:
            return d + length
    return d


@njit(cache=True)
def predict(pos, vel, acc, jrk, omg, omg1, omg2, kind, dt):
    """Gear predictor: Taylor (Pascal-matrix) extrapolation of the stored history by dt
    (pos ... omg2 updated in place; only FREE grains, and PRESCRIBED ones' positions)."""
    h2 = 0.5 * dt * dt
    h3 = dt * dt * dt / 6.0
    for i in range(pos.shape[0]):
        if kind[i] == FREE:
            for k in range(3):
                pos[i, k] += dt * vel[i, k] + h2 * acc[i, k] + h3 * jrk[i, k]
                vel[i, k] += dt * acc[i, k] + h2 * jrk[i, k]
                acc[i, k] += dt * jrk[i, k]
                omg[i, k] += dt * omg1[i, k] + h2 * omg2[i, k]
                omg1[i, k] += dt * omg2[i, k]
        elif kind[i] == PRESCRIBED:
            for k in range(3):
                pos[i, k] += dt * vel[i, k]


@njit(cache=True)
def correct(pos, vel, acc, jrk, omg, omg1, omg2, force, torque, mass, inertia, kind, dt):
    """Gear corrector: the acceleration error da = F/m - a_pred corrects every derivative.

    x += c0 dt^2/2 da, v += c1 dt/2 da, a += da (c2 = 1), j += 3 c3/dt da;
    w += r0 dt dw, w' += dw (r1 = 1), w'' += 2 r2/dt dw, with dw = T/I - w'_pred.
    pos ... omg2 updated in place from ``force``, ``torque`` (of the predicted state), ``mass``,
    ``inertia``; only FREE grains.
    """
    h2 = 0.5 * dt * dt
    for i in range(pos.shape[0]):
        if kind[i] != FREE:
            continue
        inv_m = 1.0 / mass[i]
        inv_i = 1.0 / inertia[i]
        for k in range(3):
            da = force[i, k] * inv_m - acc[i, k]
            pos[i, k] += GEAR_T0 * h2 * da
            vel[i, k] += GEAR_T1 * 0.5 * dt * da
            acc[i, k] += da
            jrk[i, k] += 3.0 * GEAR_T3 / dt * da
            dw = torque[i, k] * inv_i - omg1[i, k]
            omg[i, k] += GEAR_R0 * dt * dw
            omg1[i, k] += dw
            omg2[i, k] += 2.0 * GEAR_R2 / dt * dw


@njit(cache=True, inline="always")
def _dashpot_weight(delta, un, dt, prev):
    """Weight of the dashpot force c_n d(delta)/dt in the step where a contact opens or closes.

    The dashpot force jumps at the instants delta = 0, which fall inside a step; the Gear
    scheme responds to a jump seen at the end of a step as if it had happened half a step
    earlier (its linear response to a step force, docs/dem.md). Weighting the jump by
    1/2 + tau/dt in the first step of a contact (tau = delta / delta' = time since onset) and
    applying 1/2 - tau/dt of it in the first step after separation (tau = time since
    separation) makes the impulse that of the true onset and end instants, so e and t_col hold
    at every impact phase. Returns 1 in the middle of a contact and for dt = 0 (evaluation).
    """
    if dt == 0.0:
        return 1.0 if delta > 0.0 else 0.0
    if delta > 0.0:
        if prev != OPEN or un <= 0.0:
            return 1.0
        return 0.5 + min(delta / (un * dt), 1.0)
    if prev == OPEN or un >= 0.0:
        return 0.0
    return 0.5 - min(delta / (un * dt), 1.0)


@njit(cache=True, inline="always")
def _contact_law(delta, un, ut0, ut1, ut2, n0, n1, n2, h0, h1, h2, s0, s1, s2, mstar, prev,
                 kn_per_mass, cn_per_mass, kt_ratio, mu, dt):
    """The contact law on scalars: returns (state, f0, f1, f2, h0, h1, h2).

    (h0, h1, h2) is the spring history xi, (s0, s1, s2) the slip velocity of the previous
    evaluation.

    n: unit normal from the first body towards the second; delta: overlap; un = d(delta)/dt;
    ut: tangential slip velocity of the first body's contact point relative to the second's;
    h: tangential spring elongation xi before the step. f = force on the first body:
    -F_n n + F_t with F_n = k_n delta + c_n un (unclipped: tensile at the end of a contact,
    which ends at delta = 0), k_n = m* kn_per_mass, c_n = m* cn_per_mass.
    Tangential spring: xi is first rotated into the current contact plane (normal part
    removed, length kept), then advanced by the trapezoidal rule dt (s + ut)/2 (by ut tau in
    the first step of a contact, tau = delta/un being the time since its onset); F_t = -k_t xi, k_t = kt_ratio k_n; when
    |F_t| > mu max(F_n, 0) the contact slides: F_t is cut to the Coulomb cap and xi truncated
    to match. delta <= 0 (the first step after separation) gives the SEPARATING remainder of
    the dashpot jump (see ``_dashpot_weight``) and a zero history.
    """
    cn = mstar * cn_per_mass * _dashpot_weight(delta, un, dt, prev)
    if delta <= 0.0:
        fn = cn * un
        return SEPARATING, -fn * n0, -fn * n1, -fn * n2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    kn = mstar * kn_per_mass
    fn = kn * delta + cn * un
    dot = h0 * n0 + h1 * n1 + h2 * n2
    if dot != 0.0:
        old2 = h0 * h0 + h1 * h1 + h2 * h2
        h0 -= dot * n0
        h1 -= dot * n1
        h2 -= dot * n2
        new2 = h0 * h0 + h1 * h1 + h2 * h2
        if new2 > 0.0:
            scale = math.sqrt(old2 / new2)
            h0 *= scale
            h1 *= scale
            h2 *= scale
    if prev == OPEN:
        # a new contact has slipped only since its onset, tau = delta / un ago (<= dt)
        elapsed = min(delta / un, dt) if un > 0.0 else dt
        h0 += ut0 * elapsed
        h1 += ut1 * elapsed
        h2 += ut2 * elapsed
    else:
        # trapezoidal rule on the slip velocity: second-order accurate history
        h0 += 0.5 * dt * (s0 + ut0)
        h1 += 0.5 * dt * (s1 + ut1)
        h2 += 0.5 * dt * (s2 + ut2)
    kt = kt_ratio * kn
    f0 = -kt * h0
    f1 = -kt * h1
    f2 = -kt * h2
    ft2 = f0 * f0 + f1 * f1 + f2 * f2
    cap = mu * max(fn, 0.0)
    state = STICK
    if ft2 > cap * cap:
        state = SLIDE
        scale = cap / math.sqrt(ft2)
        f0 *= scale
        f1 *= scale
        f2 *= scale
        h0 = -f0 / kt
        h1 = -f1 / kt
        h2 = -f2 / kt
    return state, f0 - fn * n0, f1 - fn * n1, f2 - fn * n2, h0, h1, h2, ut0, ut1, ut2


@njit(cache=True, inline="always")
def _separation(i, j, pos, radius, lx, lz):
    """(d0, d1, d2, |d|^2, R_i + R_j) with d = x_j - x_i (minimum image)."""
    d0 = _min_image(pos[j, 0] - pos[i, 0], lx)
    d1 = pos[j, 1] - pos[i, 1]
    d2 = _min_image(pos[j, 2] - pos[i, 2], lz)
    return d0, d1, d2, d0 * d0 + d1 * d1 + d2 * d2, radius[i] + radius[j]


@njit(cache=True, inline="always")
def _pair_contact(p, pos, vel, omg, radius, nb_i, nb_j, nb_mstar, nb_hist, nb_state, lx, lz,
                  kn_per_mass, cn_per_mass, kt_ratio, mu, dt):
    """Contact of listed pair p = (i, j): returns (n0, n1, n2, ai, aj) + the result of
    ``_contact_law`` (state, f, new history: f the force on i), n the unit vector from i to j, ai = R_i - delta/2 and
    aj = R_j - delta/2 the lever arms to the contact point c = x_i + ai n = x_j - aj n (the
    middle of the overlap, common to both grains, so contact torques conserve angular
    momentum). m* is stored per pair (``nb_mstar``)."""
    i = nb_i[p]
    j = nb_j[p]
    d0, d1, d2, dist2, rsum = _separation(i, j, pos, radius, lx, lz)
    dist = math.sqrt(dist2)
    inv = 1.0 / dist
    n0 = d0 * inv
    n1 = d1 * inv
    n2 = d2 * inv
    delta = rsum - dist
    ai = radius[i] - 0.5 * delta
    aj = radius[j] - 0.5 * delta
    # velocity of i's contact point minus that of j's: v_i + w_i x (ai n) - v_j - w_j x (-aj n)
    u0 = vel[i, 0] - vel[j, 0] + (omg[i, 1] * ai + omg[j, 1] * aj) * n2 - (omg[i, 2] * ai + omg[j, 2] * aj) * n1
    u1 = vel[i, 1] - vel[j, 1] + (omg[i, 2] * ai + omg[j, 2] * aj) * n0 - (omg[i, 0] * ai + omg[j, 0] * aj) * n2
    u2 = vel[i, 2] - vel[j, 2] + (omg[i, 0] * ai + omg[j, 0] * aj) * n1 - (omg[i, 1] * ai + omg[j, 1] * aj) * n0
    un = u0 * n0 + u1 * n1 + u2 * n2
    return (n0, n1, n2, ai, aj) + _contact_law(
        delta, un, u0 - un * n0, u1 - un * n1, u2 - un * n2, n0, n1, n2,
        nb_hist[p, 0], nb_hist[p, 1], nb_hist[p, 2], nb_hist[p, 3], nb_hist[p, 4],
        nb_hist[p, 5], nb_mstar[p], nb_state[p], kn_per_mass, cn_per_mass, kt_ratio, mu, dt)


@njit(cache=True, inline="always")
def _wall_contact(i, w, pos, vel, omg, radius, mass, wall_y, wall_dir, wall_vel, wall_hist,
                  wall_state, kn_per_mass, cn_per_mass, kt_ratio, mu, dt):
    """Contact of grain i with flat wall w (m* = m_i): returns (n1, ai) + the result of
    ``_contact_law``; n = (0, n1, 0) points from the grain to the wall, ai = R_i - delta/2."""
    n1 = -wall_dir[w]
    delta = radius[i] - (pos[i, 1] - wall_y[w]) * wall_dir[w]
    ai = radius[i] - 0.5 * delta
    # v_i + w_i x (ai n) - v_wall
    u0 = vel[i, 0] - omg[i, 2] * ai * n1 - wall_vel[w, 0]
    u1 = vel[i, 1] - wall_vel[w, 1]
    u2 = vel[i, 2] + omg[i, 0] * ai * n1 - wall_vel[w, 2]
    un = u1 * n1
    return (n1, ai) + _contact_law(
        delta, un, u0, 0.0, u2, 0.0, n1, 0.0,
        wall_hist[i, w, 0], wall_hist[i, w, 1], wall_hist[i, w, 2], wall_hist[i, w, 3],
        wall_hist[i, w, 4], wall_hist[i, w, 5], mass[i], wall_state[i, w],
        kn_per_mass, cn_per_mass, kt_ratio, mu, dt)


@njit(cache=True, inline="always")
def _add_torque(torque, i, a0, a1, a2, f0, f1, f2):
    """torque_i += a x f."""
    torque[i, 0] += a1 * f2 - a2 * f1
    torque[i, 1] += a2 * f0 - a0 * f2
    torque[i, 2] += a0 * f1 - a1 * f0


@njit(cache=True)
def contact_forces(pos, vel, omg, radius, mass, inertia, kind, force, torque, ext_force,
                   ext_torque, gravity, nb_i, nb_j, nb_mstar, nb_hist, nb_state, nb_count,
                   wall_y, wall_dir, wall_vel, wall_hist, wall_state, lx, lz,
                   kn_per_mass, cn_per_mass, kt_ratio, mu, damping, dt):
    """force = m g + F_ext + sum of contact forces; torque = T_ext + sum (a n) x f (eqs. 4-5).

    With ``damping`` > 0 (dry bed preparation only) free grains also get -damping m v and
    -damping I w; at 0 the branch is skipped and the forces are those of eqs. (4)-(5) exactly.
    Advances every contact's spring history by dt (dt = 0 evaluates without advancing).
    An OPEN pair that does not overlap is skipped at once: its history is already zero.
    Reads the grains (pos, vel, omg, radius, mass, inertia, kind), ext_force, ext_torque and
    ``gravity`` (3,); writes force, torque; advances nb_hist, nb_state, wall_hist, wall_state.
    """
    n = pos.shape[0]
    for i in range(n):
        for k in range(3):
            force[i, k] = mass[i] * gravity[k] + ext_force[i, k]
            torque[i, k] = ext_torque[i, k]
    if damping > 0.0:
        for i in range(n):
            if kind[i] == FREE:
                for k in range(3):
                    force[i, k] -= damping * mass[i] * vel[i, k]
                    torque[i, k] -= damping * inertia[i] * omg[i, k]
    for p in range(nb_count[0]):
        if nb_state[p] == OPEN:
            _, _, _, dist2, rsum = _separation(nb_i[p], nb_j[p], pos, radius, lx, lz)
            if dist2 >= rsum * rsum:
                continue
        n0, n1, n2, ai, aj, state, f0, f1, f2, h0, h1, h2, s0, s1, s2 = _pair_contact(
            p, pos, vel, omg, radius, nb_i, nb_j, nb_mstar, nb_hist, nb_state, lx, lz,
            kn_per_mass, cn_per_mass, kt_ratio, mu, dt)
        i = nb_i[p]
        j = nb_j[p]
        nb_hist[p, 0] = h0
        nb_hist[p, 1] = h1
        nb_hist[p, 2] = h2
        nb_hist[p, 3] = s0
        nb_hist[p, 4] = s1
        nb_hist[p, 5] = s2
        nb_state[p] = OPEN if state == SEPARATING else state
        force[i, 0] += f0
        force[i, 1] += f1
        force[i, 2] += f2
        force[j, 0] -= f0
        force[j, 1] -= f1
        force[j, 2] -= f2
        if state != SEPARATING:
            _add_torque(torque, i, ai * n0, ai * n1, ai * n2, f0, f1, f2)
            _add_torque(torque, j, aj * n0, aj * n1, aj * n2, f0, f1, f2)
    for w in range(wall_y.shape[0]):
        for i in range(n):
            if kind[i] != FREE:
                continue
            if wall_state[i, w] == OPEN and (pos[i, 1] - wall_y[w]) * wall_dir[w] >= radius[i]:
                continue
            n1, ai, state, f0, f1, f2, h0, h1, h2, s0, s1, s2 = _wall_contact(
                i, w, pos, vel, omg, radius, mass, wall_y, wall_dir, wall_vel, wall_hist,
                wall_state, kn_per_mass, cn_per_mass, kt_ratio, mu, dt)
            wall_hist[i, w, 0] = h0
            wall_hist[i, w, 1] = h1
            wall_hist[i, w, 2] = h2
            wall_hist[i, w, 3] = s0
            wall_hist[i, w, 4] = s1
            wall_hist[i, w, 5] = s2
            wall_state[i, w] = OPEN if state == SEPARATING else state
            force[i, 0] += f0
            force[i, 1] += f1
            force[i, 2] += f2
            if state != SEPARATING:
                _add_torque(torque, i, 0.0, ai * n1, 0.0, f0, f1, f2)


@njit(cache=True)
def pair_mass(i, j, mass, kind):
    """m* = m_i m_j / (m_i + m_j) of grains ``i``, ``j``, or the free grain's mass against a
    fixed/prescribed one."""
    if kind[i] == FREE and kind[j] == FREE:
        return mass[i] * mass[j] / (mass[i] + mass[j])
    if kind[i] == FREE:
        return mass[i]
    return mass[j]


@njit(cache=True)
def _insertion_sort(keys, count):
    for a in range(1, count):
        key = keys[a]
        b = a - 1
        while b >= 0 and keys[b] > key:
            keys[b + 1] = keys[b]
            b -= 1
        keys[b + 1] = key


@njit(cache=True)
def _cell_axis(coord_min, coord_max, length, cut):
    """(origin, cell size, cell count) along one axis; periodic when length > 0."""
    if length > 0.0:
        count = max(1, int(length / cut))
        return 0.0, length / count, count
    count = max(1, int((coord_max - coord_min) / cut) + 1)
    return coord_min, cut, count


@njit(cache=True)
def _axis_offsets(count, periodic):
    """Distinct neighbour-cell offsets along one axis (no cell visited twice)."""
    if periodic and count == 1:
        return np.array([0])
    if periodic and count == 2:
        return np.array([0, 1])
    return np.array([-1, 0, 1])


@njit(cache=True)
def build_neighbour_list(pos, radius, mass, kind, ref_pos, nb_i, nb_j, nb_mstar, nb_hist,
                         nb_state, nb_count, lx, lz, skin):
    """Rebuild the Verlet list with cell lists (O(N)); keeps the history of surviving pairs.

    Periodic coordinates are wrapped into [0, L) first. Cells are at least 2 R_max + skin
    wide, so every pair with surface gap < skin lies in the same or an adjacent cell.
    Returns STATUS_LIST_FULL (list unchanged) if the pairs do not fit in the arrays.
    Reads pos (wrapped in place), radius, mass, kind; writes the list nb_i ... nb_count and
    ref_pos.
    """
    n = pos.shape[0]
    for i in range(n):
        if lx > 0.0:
            pos[i, 0] -= lx * math.floor(pos[i, 0] / lx)
        if lz > 0.0:
            pos[i, 2] -= lz * math.floor(pos[i, 2] / lz)
    rmax = 0.0
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for i in range(n):
        rmax = max(rmax, radius[i])
        for k in range(3):
            lo[k] = min(lo[k], pos[i, k])
            hi[k] = max(hi[k], pos[i, k])
    cut = 2.0 * rmax + skin
    ox, sx, cx = _cell_axis(lo[0], hi[0], lx, cut)
    oy, sy, cy = _cell_axis(lo[1], hi[1], 0.0, cut)
    oz, sz, cz = _cell_axis(lo[2], hi[2], lz, cut)
    head = np.full(cx * cy * cz, -1, dtype=np.int64)
    nxt = np.empty(n, dtype=np.int64)
    cell = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        ix = min(cx - 1, max(0, int((pos[i, 0] - ox) / sx)))
        iy = min(cy - 1, max(0, int((pos[i, 1] - oy) / sy)))
        iz = min(cz - 1, max(0, int((pos[i, 2] - oz) / sz)))
        cell[i, 0] = ix
        cell[i, 1] = iy
        cell[i, 2] = iz
        c = (ix * cy + iy) * cz + iz
        nxt[i] = head[c]
        head[c] = i
    offx = _axis_offsets(cx, lx > 0.0)
    offy = _axis_offsets(cy, False)
    offz = _axis_offsets(cz, lz > 0.0)
    cap = nb_i.shape[0]
    new_i = np.empty(cap, dtype=np.int64)
    new_j = np.empty(cap, dtype=np.int64)
    buf = np.empty(n, dtype=np.int64)
    count = 0
    for i in range(n):
        found = 0
        for a in offx:
            jx = cell[i, 0] + a
            if lx > 0.0:
                jx %= cx
            elif jx < 0 or jx >= cx:
                continue
            for b in offy:
                jy = cell[i, 1] + b
                if jy < 0 or jy >= cy:
                    continue
                for c in offz:
                    jz = cell[i, 2] + c
                    if lz > 0.0:
                        jz %= cz
                    elif jz < 0 or jz >= cz:
                        continue
                    j = head[(jx * cy + jy) * cz + jz]
                    while j >= 0:
                        if j > i and (kind[i] == FREE or kind[j] == FREE):
                            d0 = _min_image(pos[j, 0] - pos[i, 0], lx)
                            d1 = pos[j, 1] - pos[i, 1]
                            d2 = _min_image(pos[j, 2] - pos[i, 2], lz)
                            reach = radius[i] + radius[j] + skin
                            if d0 * d0 + d1 * d1 + d2 * d2 < reach * reach:
                                buf[found] = j
                                found += 1
                        j = nxt[j]
        if count + found > cap:
            return STATUS_LIST_FULL
        _insertion_sort(buf, found)
        for a in range(found):
            new_i[count + a] = i
            new_j[count + a] = buf[a]
        count += found
    # transfer the spring history of pairs present in both lists (both sorted by (i, j))
    new_hist = np.zeros((count, nb_hist.shape[1]))
    new_state = np.zeros(count, dtype=np.int8)
    old = 0
    for p in range(count):
        while old < nb_count[0] and (nb_i[old] < new_i[p] or (nb_i[old] == new_i[p] and nb_j[old] < new_j[p])):
            old += 1
        if old < nb_count[0] and nb_i[old] == new_i[p] and nb_j[old] == new_j[p]:
            for k in range(nb_hist.shape[1]):
                new_hist[p, k] = nb_hist[old, k]
            new_state[p] = nb_state[old]
    for p in range(count):
        nb_i[p] = new_i[p]
        nb_j[p] = new_j[p]
        nb_mstar[p] = pair_mass(new_i[p], new_j[p], mass, kind)
        for k in range(nb_hist.shape[1]):
            nb_hist[p, k] = new_hist[p, k]
        nb_state[p] = new_state[p]
    nb_count[0] = count
    for i in range(n):
        for k in range(3):
            ref_pos[i, k] = pos[i, k]
    return STATUS_OK


@njit(cache=True)
def _needs_rebuild(pos, ref_pos, kind, skin):
    """True when the two largest displacements since the last build sum to >= skin."""
    d1 = 0.0
    d2 = 0.0
    for i in range(pos.shape[0]):
        if kind[i] == FIXED:
            continue
        s = 0.0
        for k in range(3):
            s += (pos[i, k] - ref_pos[i, k]) ** 2
        if s > d2 * d2:
            s = math.sqrt(s)
            if s > d1:
                d2 = d1
                d1 = s
            else:
                d2 = s
    return d1 + d2 >= skin


@njit(cache=True)
def advance(pos, vel, acc, jrk, omg, omg1, omg2, radius, mass, inertia, kind,
            force, torque, ext_force, ext_torque, gravity,
            nb_i, nb_j, nb_mstar, nb_hist, nb_state, nb_count, ref_pos,
            wall_y, wall_dir, wall_vel, wall_hist, wall_state, lx, lz, skin,
            kn_per_mass, cn_per_mass, kt_ratio, mu, damping, dt, nsteps, predicted, clock,
            counters):
    """Advance the DEM state by ``nsteps`` steps of length dt (predict, list check, forces,
    correct) with the external force/torque held fixed; no Python between steps.

    ``clock[0]`` (the time) is advanced by dt per step, so it does not depend on how the
    steps are split between calls; ``counters`` = [steps, rebuilds] (int64) is incremented.
    Returns (steps done, status).
    STATUS_LIST_FULL means the pairs no longer fit in the list arrays: the step that found it
    has been predicted but not corrected; grow the arrays and call again with
    ``predicted=True`` so that its prediction is not repeated.
    Takes every array of the layout (module docstring) and updates the state, the list and the
    wall histories in place; ``nsteps`` the steps to take.
    """
    for s in range(nsteps):
        if not (predicted and s == 0):
            predict(pos=pos, vel=vel, acc=acc, jrk=jrk, omg=omg, omg1=omg1, omg2=omg2, kind=kind,
                    dt=dt)
        if _needs_rebuild(pos, ref_pos, kind, skin):
            status = build_neighbour_list(pos=pos, radius=radius, mass=mass, kind=kind,
                                          ref_pos=ref_pos, nb_i=nb_i, nb_j=nb_j, nb_mstar=nb_mstar,
                                          nb_hist=nb_hist, nb_state=nb_state, nb_count=nb_count,
                                          lx=lx, lz=lz, skin=skin)
            if status != STATUS_OK:
                return s, status
            counters[1] += 1
        contact_forces(pos=pos, vel=vel, omg=omg, radius=radius, mass=mass, inertia=inertia,
                       kind=kind, force=force, torque=torque, ext_force=ext_force,
                       ext_torque=ext_torque, gravity=gravity, nb_i=nb_i, nb_j=nb_j,
                       nb_mstar=nb_mstar, nb_hist=nb_hist, nb_state=nb_state, nb_count=nb_count,
                       wall_y=wall_y, wall_dir=wall_dir, wall_vel=wall_vel, wall_hist=wall_hist,
                       wall_state=wall_state, lx=lx, lz=lz, kn_per_mass=kn_per_mass,
                       cn_per_mass=cn_per_mass, kt_ratio=kt_ratio, mu=mu, damping=damping, dt=dt)
        correct(pos=pos, vel=vel, acc=acc, jrk=jrk, omg=omg, omg1=omg1, omg2=omg2, force=force,
                torque=torque, mass=mass, inertia=inertia, kind=kind, dt=dt)
        clock[0] += dt
        counters[0] += 1
    return nsteps, STATUS_OK


@njit(cache=True)
def contact_moments(pos, vel, omg, radius, mass, kind, nb_i, nb_j, nb_mstar, nb_hist,
                    nb_state, nb_count, wall_y, wall_dir, wall_vel, wall_hist, wall_state,
                    lx, lz, kn_per_mass, cn_per_mass, kt_ratio, mu, moment, pairs, pair_force,
                    pair_branch):
    """Per-grain contact moment M_p = sum_q f^{pq} (x) r^{pc} at the current state, with
    r^{pc} = (R_p - delta/2) n^{pq} the lever arm to the contact point used for the torques
    (so the antisymmetric part of M_p is the contact torque). Contacts with fixed grains and
    walls count in the mobile grain's moment (a fixed grain gets its own side too).

    Also fills the contact list and returns its length: ``pairs`` (i, j), j = -1 - w for wall
    w; ``pair_force``: force on i; ``pair_branch``: x_j - x_i (minimum image), for a wall the
    vector from the centre to the contact point. Nothing is advanced (dt = 0).
    Reads the grains, the list and the wall histories; ``moment`` (N, 3, 3) is overwritten,
    ``pairs``, ``pair_force``, ``pair_branch`` (rows of at least the contact count) filled.
    """
    moment[:] = 0.0
    m = 0
    for p in range(nb_count[0]):
        _, _, _, dist2, rsum = _separation(nb_i[p], nb_j[p], pos, radius, lx, lz)
        if dist2 >= rsum * rsum:
            continue
        n0, n1, n2, ai, aj, _, f0, f1, f2, _, _, _, _, _, _ = _pair_contact(
            p, pos, vel, omg, radius, nb_i, nb_j, nb_mstar, nb_hist, nb_state, lx, lz,
            kn_per_mass, cn_per_mass, kt_ratio, mu, 0.0)
        i = nb_i[p]
        j = nb_j[p]
        f = (f0, f1, f2)
        nrm = (n0, n1, n2)
        for a in range(3):
            for b in range(3):
                # grain j: (-f) (x) (-aj n)
                moment[i, a, b] += f[a] * ai * nrm[b]
                moment[j, a, b] += f[a] * aj * nrm[b]
        pairs[m, 0] = i
        pairs[m, 1] = j
        for k in range(3):
            pair_force[m, k] = f[k]
            pair_branch[m, k] = math.sqrt(dist2) * nrm[k]
        m += 1
    for w in range(wall_y.shape[0]):
        for i in range(pos.shape[0]):
            if kind[i] != FREE or (pos[i, 1] - wall_y[w]) * wall_dir[w] >= radius[i]:
                continue
            n1, ai, _, f0, f1, f2, _, _, _, _, _, _ = _wall_contact(
                i, w, pos, vel, omg, radius, mass, wall_y, wall_dir, wall_vel, wall_hist,
                wall_state, kn_per_mass, cn_per_mass, kt_ratio, mu, 0.0)
            f = (f0, f1, f2)
            for a in range(3):
                moment[i, a, 1] += f[a] * ai * n1
            pairs[m, 0] = i
            pairs[m, 1] = -1 - w
            for k in range(3):
                pair_force[m, k] = f[k]
            pair_branch[m, 0] = 0.0
            pair_branch[m, 1] = ai * n1
            pair_branch[m, 2] = 0.0
            m += 1
    return m
