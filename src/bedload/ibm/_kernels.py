"""Numba kernels of the immersed-boundary method (paper Sec. II A–B, eqs. 3, 6, 7; DESIGN.md §4).

Every kernel works on ONE set of grid nodes given explicitly, so it adapts to any array layout:

    node (i, j, k) sits at   x = ((i + o0) h, (j + o1) h, (k + o2) h),  0 <= i < n0, ...
    and is stored at         field[i + g0, j + g1, k + g2]

``o`` is the node-position offset of the staggered set in cells (u of a MAC grid: (0, ½, ½);
v: (½, 0, ½); w: (½, ½, 0); cell centres: (½, ½, ½)), ``n`` the node counts, ``g`` the ghost
offset of the array, ``periodic`` one flag per axis. On a periodic axis node indices wrap
(i mod n) and the separation r = x − x_p keeps the image shift, so periodic images are included.
On a bounded axis nodes outside [0, n) do not exist and are skipped.

Marker entries. A particle touches the nodes within R + Δ_α/2 of its centre; for each touched
node the kernels list one *entry* (node index, particle, α_p, r), O(cells touched) per particle.
Where the diffuse shells of several grains overlap a node carries several entries; the node's
solid fraction is α = min(1, Σ_p α_p) and the forcing there is shared among the grains in
proportion to α_p (docs/ibm.md).

Solid-fraction profile (sinusoidal transition of thickness Δ_α around the sphere of radius R):

    s = |r| − R,   α_p = 1                         s <= −Δ_α/2
                   α_p = ½ (1 − sin(π s / Δ_α))     |s| <  Δ_α/2
                   α_p = 0                         s >=  Δ_α/2
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def sinusoidal_fraction(s: float, thickness: float) -> float:
    """α_p at signed distance ``s`` = |r| − R from the surface (the profile drawn above)."""
    half = 0.5 * thickness
    if s <= -half:
        return 1.0
    if s >= half:
        return 0.0
    return 0.5 * (1.0 - math.sin(math.pi * s / thickness))


@njit(cache=True)
def _index_range(centre, reach, h, offset, n, periodic):
    """First and last node index (unwrapped) within ``reach`` of ``centre`` on one axis."""
    lo = int(math.ceil((centre - reach) / h - offset))
    hi = int(math.floor((centre + reach) / h - offset))
    if not periodic:
        lo = max(lo, 0)
        hi = min(hi, n - 1)
    return lo, hi


@njit(cache=True)
def marker_entries(centres, radii, thickness, h, offset, n, periodic):
    """List the (node, particle, α_p, r) entries of every particle on one node set.

    centres (P, 3), radii (P,); returns ``idx`` (M, 3) int64 wrapped node indices, ``part`` (M,)
    int64, ``alpha`` (M,) α_p, ``r`` (M, 3) node − centre separation (image shift kept).
    Only nodes with α_p > 0 are listed. Cost: the nodes of each particle's bounding box.
    """
    P = centres.shape[0]
    capacity = 0
    for p in range(P):
        reach = radii[p] + 0.5 * thickness
        box = 1
        for a in range(3):
            lo, hi = _index_range(centres[p, a], reach, h, offset[a], n[a], periodic[a])
            box *= max(hi - lo + 1, 0)
        # lattice points within the ball of radius ``reach``: at most the ball grown by half a
        # cell diagonal, in cell volumes
        ball = 4.0 / 3.0 * math.pi * (reach / h + 0.8660254037844387) ** 3
        capacity += min(box, int(ball) + 1)
    idx = np.empty((capacity, 3), np.int64)
    part = np.empty(capacity, np.int64)
    alpha = np.empty(capacity, np.float64)
    r = np.empty((capacity, 3), np.float64)
    m = 0
    for p in range(P):
        reach = radii[p] + 0.5 * thickness
        lo0, hi0 = _index_range(centres[p, 0], reach, h, offset[0], n[0], periodic[0])
        lo1, hi1 = _index_range(centres[p, 1], reach, h, offset[1], n[1], periodic[1])
        lo2, hi2 = _index_range(centres[p, 2], reach, h, offset[2], n[2], periodic[2])
        reach2 = reach * reach
        for i in range(lo0, hi0 + 1):
            rx = (i + offset[0]) * h - centres[p, 0]
            for j in range(lo1, hi1 + 1):
                ry = (j + offset[1]) * h - centres[p, 1]
                left = reach2 - rx * rx - ry * ry
                if left < 0.0:
                    continue
                # only the k of this row inside the ball of radius ``reach``
                half = math.sqrt(left)
                k_lo = max(lo2, int(math.ceil((centres[p, 2] - half) / h - offset[2])))
                k_hi = min(hi2, int(math.floor((centres[p, 2] + half) / h - offset[2])))
                for k in range(k_lo, k_hi + 1):
                    rz = (k + offset[2]) * h - centres[p, 2]
                    dist = math.sqrt(rx * rx + ry * ry + rz * rz)
                    a_p = sinusoidal_fraction(dist - radii[p], thickness)
                    if a_p <= 0.0:
                        continue
                    idx[m, 0] = i % n[0]
                    idx[m, 1] = j % n[1]
                    idx[m, 2] = k % n[2]
                    part[m] = p
                    alpha[m] = a_p
                    r[m, 0] = rx
                    r[m, 1] = ry
                    r[m, 2] = rz
                    m += 1
    return idx[:m], part[:m], alpha[:m], r[:m]


@njit(cache=True)
def flat_nodes(idx, ghost, shape):
    """C-order flat index of every entry's node in an array of ``shape`` (ghosts included)."""
    out = np.empty(idx.shape[0], np.int64)
    for m in range(idx.shape[0]):
        out[m] = ((idx[m, 0] + ghost[0]) * shape[1] + idx[m, 1] + ghost[1]) * shape[2] + idx[m, 2] + ghost[2]
    return out


@njit(cache=True)
def set_fraction(node, alpha, out):
    """Raw Σ_p α_p at the listed nodes of the flat array ``out`` (which is zero there)."""
    for m in range(node.shape[0]):
        out[node[m]] += alpha[m]


@njit(cache=True)
def cap_fraction(node, out):
    """α = min(1, Σ_p α_p) at the listed nodes."""
    for m in range(node.shape[0]):
        if out[node[m]] > 1.0:
            out[node[m]] = 1.0


@njit(cache=True)
def clear_fraction(node, out):
    for m in range(node.shape[0]):
        out[node[m]] = 0.0


@njit(cache=True)
def _neighbour(i, step, n, periodic):
    """Index of node i + step on one axis: wrapped if periodic, −1 if it does not exist."""
    q = i + step
    if periodic:
        return q % n
    if q < 0 or q >= n:
        return -1
    return q


@njit(cache=True)
def forcing_geometry(idx, part, alpha, r, radii, raw_fraction, ghost, shape, n, periodic, h):
    """Per entry, what the forcing needs and does not change within a substep.

    ``share`` = α_p / Σ_q α_q, ``total`` = min(1, Σ_q α_q) (from the raw sums ``raw_fraction``,
    flat), ``scale`` = R/|r| (the surface point x_p + R n), and the multidirectional linear
    interpolation U_I of Ikeno & Kajishima (2007) as U_I = u_s + Σ_a β_a (ũ(nb_a) − u_s).

    Along each axis a the interpolation runs between the surface velocity u_s (at the normal
    distance s = |r| − R behind the node) and the predictor at the next node on the fluid side
    (x + σ h e_a, σ = sign r_a, at normal distance s + h|n_a|)::

        U_a = u_s + (ũ(x + σ h e_a) − u_s) s / (s + h |n_a|)

    blended with the weights n_a² of the outward normal n = r/|r|: β_a = n_a² c_a / Σ n_b²,
    c_a = s/(s + h|n_a|). Exact for a field linear in the normal distance that equals u_s on a
    plane surface. Axes whose fluid node lies less than h|n_a|/2 outside the surface (deep
    nodes, where 1 − α ≈ 0) or does not exist (a wall) are left out; with none, U_I = u_s.
    ``nb`` holds the flat neighbour indices (−1: unused).
    """
    M = idx.shape[0]
    share = np.empty(M)
    total = np.empty(M)
    scale = np.empty(M)
    nb = np.full((M, 3), -1, np.int64)
    beta = np.zeros((M, 3))
    for m in range(M):
        i, j, k = idx[m, 0], idx[m, 1], idx[m, 2]
        flat = ((i + ghost[0]) * shape[1] + j + ghost[1]) * shape[2] + k + ghost[2]
        raw = raw_fraction[flat]
        share[m] = alpha[m] / raw
        total[m] = min(1.0, raw)
        norm = math.sqrt(r[m, 0] ** 2 + r[m, 1] ** 2 + r[m, 2] ** 2)
        radius = radii[part[m]]
        scale[m] = radius / norm if norm > 0.0 else 0.0
        if norm == 0.0 or total[m] >= 1.0:
            continue
        s = norm - radius
        weight = 0.0
        for a in range(3):
            reach = h * abs(r[m, a]) / norm
            if reach == 0.0 or s + reach < 0.5 * reach:
                continue
            base = i if a == 0 else (j if a == 1 else k)
            one = _neighbour(base, 1 if r[m, a] > 0.0 else -1, n[a], periodic[a])
            if one < 0:
                continue
            ii, jj, kk = (one if a == 0 else i), (one if a == 1 else j), (one if a == 2 else k)
            nb[m, a] = ((ii + ghost[0]) * shape[1] + jj + ghost[1]) * shape[2] + kk + ghost[2]
            w = reach * reach
            beta[m, a] = w * s / (s + reach)
            weight += w
        if weight > 0.0:
            for a in range(3):
                beta[m, a] /= weight
    return share, total, scale, nb, beta


@njit(cache=True)
def _rigid_velocity(velocity, omega, p, c, rx, ry, rz):
    """Component c of u_p + ω_p × r."""
    if c == 0:
        return velocity[p, 0] + omega[p, 1] * rz - omega[p, 2] * ry
    if c == 1:
        return velocity[p, 1] + omega[p, 2] * rx - omega[p, 0] * rz
    return velocity[p, 2] + omega[p, 0] * ry - omega[p, 1] * rx


@njit(cache=True)
def ibm_forcing(field, component, node, part, r, share, total, scale, nb, beta, velocity, omega,
                dt, cell_volume, scratch, force, sum_force, sum_torque, sum_moment):
    """IBM body force of eq. (3) on one velocity component (flat arrays), added into ``force``.

    f = α (U_d − ũ) / Δt_k,  U_d = α (u_p + ω_p × r) + (1 − α) U_I,  α = min(1, Σ_p α_p),
    ũ = ``field`` (the predictor), Δt_k = ``dt`` the RK substep length, U_I from
    ``forcing_geometry``. Where shells overlap U_d is the share-weighted (α_p/Σα) mean of the
    grains' targets and f is shared among them in the same proportions; each grain's share is
    summed into ``sum_force`` (∫f), ``sum_torque`` (∫r×f) and ``sum_moment`` (∫f⊗r).
    ``scratch`` is a zeroed flat array of the field's size (left zeroed).
    """
    M = node.shape[0]
    for m in range(M):
        p = part[m]
        target = _rigid_velocity(velocity, omega, p, component, r[m, 0], r[m, 1], r[m, 2])
        a_tot = total[m]
        if a_tot < 1.0:
            us = _rigid_velocity(velocity, omega, p, component, scale[m] * r[m, 0],
                                 scale[m] * r[m, 1], scale[m] * r[m, 2])
            interpolated = us
            for a in range(3):
                if nb[m, a] >= 0:
                    interpolated += beta[m, a] * (field[nb[m, a]] - us)
            target = a_tot * target + (1.0 - a_tot) * interpolated
        scratch[node[m]] += share[m] * target
    for m in range(M):
        q = node[m]
        f = share[m] * total[m] * (scratch[q] - field[q]) / dt
        force[q] += f
        p = part[m]
        fv = f * cell_volume
        sum_force[p, component] += fv
        if component == 0:
            sum_torque[p, 1] += r[m, 2] * fv
            sum_torque[p, 2] -= r[m, 1] * fv
        elif component == 1:
            sum_torque[p, 2] += r[m, 0] * fv
            sum_torque[p, 0] -= r[m, 2] * fv
        else:
            sum_torque[p, 0] += r[m, 1] * fv
            sum_torque[p, 1] -= r[m, 0] * fv
        for b in range(3):
            sum_moment[p, component, b] += fv * r[m, b]
    for m in range(M):
        scratch[node[m]] = 0.0


@njit(cache=True)
def add_field_moments(field, ghost, component, idx, part, alpha, r, cell_volume,
                      integral, angular, moment):
    """α_p-weighted integrals of one velocity component over each particle.

    integral[p, c] += Σ α_p u_c h³,  angular[p] += Σ α_p r × (u_c e_c) h³,
    moment[p, c, j] += Σ α_p u_c r_j h³ — applied to (u^k − u^{k−1})/Δt_k they give the rate of
    change of the fluid momentum inside the particle (eqs. 6–7, Kempe & Fröhlich 2012).
    """
    g0, g1, g2 = ghost[0], ghost[1], ghost[2]
    for m in range(part.shape[0]):
        p = part[m]
        v = alpha[m] * field[idx[m, 0] + g0, idx[m, 1] + g1, idx[m, 2] + g2] * cell_volume
        integral[p, component] += v
        if component == 0:
            angular[p, 1] += r[m, 2] * v
            angular[p, 2] -= r[m, 1] * v
        elif component == 1:
            angular[p, 2] += r[m, 0] * v
            angular[p, 0] -= r[m, 2] * v
        else:
            angular[p, 0] += r[m, 1] * v
            angular[p, 1] -= r[m, 0] * v
        for b in range(3):
            moment[p, component, b] += v * r[m, b]


@njit(cache=True)
def _film_resistance(gap, roughness, cutoff, subtract):
    """1/(δ + η_e), less its value at the cut-off δ_c where ``subtract`` (eq. D1's gap factor)."""
    value = 1.0 / (gap + roughness)
    if subtract:
        value -= 1.0 / (cutoff + roughness)
    return value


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
    """
    for m in range(pairs.shape[0]):
        i, j = pairs[m, 0], pairs[m, 1]
        d = np.empty(3)
        for a in range(3):
            d[a] = positions[j, a] - positions[i, a]
            if periodic[a]:
                d[a] -= box[a] * round(d[a] / box[a])
        dist = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        mean_r = 0.5 * (radii[i] + radii[j])
        gap = dist - radii[i] - radii[j]
        limit = cutoff if cutoff > 0.0 else 0.5 * mean_r
        if gap < 0.0 or gap > limit or dist == 0.0:
            continue
        reduced = radii[i] * radii[j] / (radii[i] + radii[j])
        approach = 0.0
        for a in range(3):
            approach += (velocities[i, a] - velocities[j, a]) * d[a] / dist
        magnitude = -6.0 * math.pi * viscosity * approach * reduced * reduced * _film_resistance(
            gap, roughness * mean_r, limit, subtract)
        for a in range(3):
            f = magnitude * d[a] / dist
            force[i, a] += f
            force[j, a] -= f


@njit(cache=True)
def wall_lubrication_forces(positions, velocities, radii, axis, wall, side, viscosity, roughness,
                            cutoff, subtract, force):
    """Eq. (D1) between each sphere and the plane wall x_axis = ``wall`` (the limit R_j → ∞).

    ``side`` = +1 for a wall below the spheres (bottom), −1 above (top); the wall is at rest.
    f = −6π η (u·n) [1/(δ_n + η_e) − s/(δ_c + η_e)] R² n, n = −side e_axis the unit vector
    towards the wall, η_e = ``roughness`` · R, active for 0 <= δ_n <= δ_c; ``cutoff`` and
    ``subtract`` as in ``lubrication_forces`` (the paper: δ_c = R/2, s = 0).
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
def _value_along(field, ghost, i, j, k, axis, q):
    """field at node (i, j, k) with its index on ``axis`` replaced by ``q``."""
    if axis == 0:
        return field[q + ghost[0], j + ghost[1], k + ghost[2]]
    if axis == 1:
        return field[i + ghost[0], q + ghost[1], k + ghost[2]]
    return field[i + ghost[0], j + ghost[1], q + ghost[2]]


@njit(cache=True)
def _shift(q, step, n, periodic):
    """Node index q + step on one axis; wrapped if periodic, clamped to [0, n) otherwise."""
    s = q + step
    if periodic:
        return s % n
    return min(max(s, 0), n - 1)


@njit(cache=True)
def _component(i, j, k, axis):
    return i if axis == 0 else (j if axis == 1 else k)


@njit(cache=True)
def _face_value(field, ghost, count, periodic, c, i, j, k):
    """Velocity component c averaged onto the cell centre (i, j, k): ½ (U[q] + U[q + e_c])."""
    ii, jj, kk = i, j, k
    if c == 0:
        ii = _shift(i, 1, count[0], periodic[0])
    elif c == 1:
        jj = _shift(j, 1, count[1], periodic[1])
    else:
        kk = _shift(k, 1, count[2], periodic[2])
    return 0.5 * (field[i + ghost[0], j + ghost[1], k + ghost[2]]
                  + field[ii + ghost[0], jj + ghost[1], kk + ghost[2]])


@njit(cache=True)
def _gradient_at_centre(field, ghost, count, periodic, c, a, i, j, k, h):
    """∂u_c/∂x_a at cell centre (i, j, k) of a MAC grid (u_c on the faces normal to c).

        a == c:  (U[i + e_c] − U[i]) / h                       (the two faces of the cell)
        a != c:  (Ū(i + e_a) − Ū(i − e_a)) / (2h), Ū the centre average of the two faces;
                 one-sided (over h) at a bounded end of axis a.
    """
    if a == c:
        return (_value_along(field, ghost, i, j, k, c, _shift(_component(i, j, k, c), 1, count[c], periodic[c]))
                - field[i + ghost[0], j + ghost[1], k + ghost[2]]) / h
    q = _component(i, j, k, a)
    hi = _shift(q, 1, count[a], periodic[a])
    lo = _shift(q, -1, count[a], periodic[a])
    span = 2 if periodic[a] else hi - lo
    ip, jp, kp = (hi if a == 0 else i), (hi if a == 1 else j), (hi if a == 2 else k)
    im, jm, km = (lo if a == 0 else i), (lo if a == 1 else j), (lo if a == 2 else k)
    return (_face_value(field, ghost, count, periodic, c, ip, jp, kp)
            - _face_value(field, ghost, count, periodic, c, im, jm, km)) / (span * h)


@njit(cache=True)
def add_stress_integral(u, v, w, ghosts, counts, periodic, pressure, pressure_ghost, pressure_scale,
                        h, viscosity, idx, part, alpha, out):
    """out[p] += Σ α_p σ h³ over the cell-centre entries, σ = −s p I + η (∇u + ∇uᵀ) (dynamic).

    ``pressure_scale`` s converts the stored pressure to a stress (ρ_f for a kinematic pressure).

    MAC layout: u_c on the faces normal to axis c (``counts[c]``, ``ghosts[c]`` per axis), p at
    the cell centres; the gradients at a centre come from ``_gradient_at_centre``.
    """
    cell_volume = h * h * h
    grad = np.empty((3, 3))
    for m in range(part.shape[0]):
        i, j, k = idx[m, 0], idx[m, 1], idx[m, 2]
        for c in range(3):
            field = u if c == 0 else (v if c == 1 else w)
            for a in range(3):
                grad[c, a] = _gradient_at_centre(field, ghosts[c], counts[c], periodic, c, a, i, j, k, h)
        p_value = pressure_scale * pressure[i + pressure_ghost[0], j + pressure_ghost[1], k + pressure_ghost[2]]
        wgt = alpha[m] * cell_volume
        q = part[m]
        for a in range(3):
            for b in range(3):
                sigma = viscosity * (grad[a, b] + grad[b, a])
                if a == b:
                    sigma -= p_value
                out[q, a, b] += wgt * sigma
