"""Numba kernels of the immersed-boundary method (paper Sec. II A–B, eqs. 3, 6, 7; docs/ibm.md).

Every kernel works on ONE set of grid nodes given explicitly, so it adapts to any array layout:

    node (i, j, k) sits at   x = ((i + o0) h, (j + o1) h, (k + o2) h),  0 <= i < n0, ...
    and is stored at         field[i + g0, j + g1, k + g2]   (flat: ((i+g0) s1 + j+g1) s2 + k+g2)

``o`` is the node-position offset of the staggered set in cells (u of a MAC grid: (0, ½, ½);
v: (½, 0, ½); w: (½, ½, 0); cell centres: (½, ½, ½)), ``n`` the node counts, ``g`` the ghost
offset of the array, ``s`` its shape, ``periodic`` one flag per axis. On a periodic axis node
indices wrap (i mod n) and the separation r = x − x_p keeps the image shift, so periodic images
are included. On a bounded axis nodes outside [0, n) do not exist and are skipped.

Marker entries. A particle touches the nodes within R + Δ_α/2 of its centre; each touched node
with α_p > 0 is one *entry* (node, particle, α_p), O(cells touched) per particle. Entries are
stored particle-major as *chords*, runs of consecutive nodes along z at one (i, j)::

        z →   k0   k0+1  ...  k0+len−1          rows[c] = (i, j, k0, len, i', j', k0', d0, d1):
    (i, j)    ○─────○────●────●───○───○          unwrapped, length, wrapped, deep run [d0, d1)
              shell       deep      shell        row_entry[c] = index of the chord's first entry
              t < d0   d0 <= t < d1  t >= d1     row_shell[c] = its first shell slot
                                                weight[e]    = α_p of entry e
                                                shell[s]     = (α_p, R/|r|, β_0, β_1, β_2)
                                                code[s]      = axes kept (bits 0-2), r_z > 0 (bit 3)

    particle p owns chords row_range[p, 0] .. row_range[p, 1] − 1, in the order i, j, k ascending.

r is recomputed from the unwrapped indices ((i + o0) h − x_p0, ...), never stored; a chord is
split at the periodic seam of z, so its nodes are consecutive in memory (node0 + t). The nodes
deeper than R − Δ_α/2 form the chord's *deep run* (α_p = 1, U_d = u_p + ω_p × r: nothing stored
per node); the others are *shell* entries, whose slots (consecutive per particle: entry t of
chord c in slot row_shell[c] + t, less d1 − d0 after the deep run) hold α_p and the geometric
factors of the interpolation U_I (``_interpolation_weights``), computed once per build for
both forcing subloops, and a 1-byte code from which the forcing finds the fluid-side
neighbours (``_shell_neighbours``). The forcing thus runs each chord in three loops without a
per-entry branch.

Where the diffuse shells of several grains overlap a node carries several entries (kind SHARED,
listed once more in a small *shared list*); the node's solid fraction is α = min(1, Σ_p α_p) and the
forcing there is shared among the grains in proportion to α_p (docs/ibm.md). Every other entry
(kind SINGLE) is its node's only one, so a loop over particles writes each of those nodes from
one thread: the parallel kernels run over particles (prange over one particle range per
thread, ``chunks``) and never race; the shared list is handled serially after them.

Solid-fraction profile (sinusoidal transition of thickness Δ_α around the sphere of radius R):

    s = |r| − R,   α_p = 1                         s <= −Δ_α/2
                   α_p = ½ (1 − sin(π s / Δ_α))     |s| <  Δ_α/2
                   α_p = 0                         s >=  Δ_α/2

Arguments. Called from Python by keyword (``boundary``, ``nodes``), so two swapped
arrays cannot pass silently. The groups that recur:

    centres (P, 3), radii (P,)        the particles (in the order of their markers)
    h, offset (3,), n (3,), periodic  the node set: spacing, position offset (cells), node counts,
                                      periodic flag per axis (``nodes.NodeSet``)
    ghost (3,), shape (3,)            the ghost offset and the shape of the set's arrays
    field, force (flat)               one array of the set (``shape``, ghosts included), flattened:
                                      u on the x faces, v on the y faces, w on the z faces, or a
                                      cell-centre quantity for the centre set
    chunks (T + 1,)                   the particle range of each thread (``nodes.balanced_chunks``)
    rows, row_entry, row_shell, row_range, row_shared, weight, shell, code, kind
                                      the markers of the set (the chord layout above,
                                      ``nodes.Markers``)

No fastmath; every per-particle sum is taken by one thread in entry order, so results do not
depend on the thread count (bit-for-bit restarts). The kernels whose loops must vectorise or
lose no time on numba's division-by-zero test use ``error_model="numpy"`` (IEEE results, the
same bits; their divisors are never zero, or the result is discarded by a select).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def _prefetch(typingctx, array, index):
    """Hint the cache to fetch ``array[index]`` (1-D; llvm.prefetch, a hint that never faults,
    so an index past the array is harmless)."""
    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False)
        i8p, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
        # declare_intrinsic mangles the name for the llvmlite in use (p0i8 or p0), as numba's
        # own memset does, so the kernel builds with every numba the package allows
        fn = builder.module.declare_intrinsic(
            "llvm.prefetch", [i8p], ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]))
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])  # read, keep, data
        return context.get_dummy_value()
    return types.void(array, index), codegen


SINGLE = 0
"""Entry kind: the only entry of its node."""
CANDIDATE = 1
"""Entry kind during a build: within reach of another grain (or image), resolved to SINGLE/SHARED."""
SHARED = 2
"""Entry kind: its node has entries of several grains (or images)."""

OVERLAP_MARGIN = 0.01
"""Safety margin (in h) of the overlap test that selects the CANDIDATE entries: far above the
rounding of r, so every truly shared entry is a candidate."""

PREFETCH_CHORDS = 8
"""The forcing and the load integrals ask the cache for the field (and force) lines of the chord
this many chords ahead (``_prefetch``): inside a step those lines come from memory, and the
chord starts jump too irregularly for the hardware prefetchers (measured: 8 chords ahead, with
the x neighbours, cuts the forcing by 15 % and the load integrals by 18 % with cold caches)."""

ROW_BLOCK = 4
"""``fill_markers`` evaluates a row's nodes in multiples of this (LLVM vectorises that loop 4
wide here): the few nodes past the row's end cost less than a scalar remainder loop."""

DEEP_MARGIN = 1e-6
"""Margin (in h) inside R − Δ_α/2 of the chord of nodes given α_p = 1 without evaluating the
profile: far above the rounding of the chord ends, so every node it holds has α_p = 1 exactly."""


@njit(cache=True)
def sinusoidal_fraction(s: float, thickness: float) -> float:
    """α_p at signed distance ``s`` = |r| − R from the surface across a transition of width
    ``thickness`` = Δ_α (the profile drawn above)."""
    return _profile(s, 0.5 * thickness, math.pi / thickness)


_SINE_TAYLOR = tuple((-1.0) ** m / math.factorial(2 * m + 1) for m in range(1, 11))
"""Taylor coefficients of sin x / x − 1 in x² up to x²⁰: on |x| <= π/2 the first term left out
is below 2e-18, so ``_sine``'s error is its own rounding (measured: at most 2 ulp from
``math.sin``, 2.3e-16)."""


@njit(cache=True, inline="always")
def _sine(x):
    """sin x for |x| <= π/2 (the profile's range): its Taylor polynomial to x²¹ in Horner form,
    within 2 ulp of ``math.sin`` and half its cost here (no range reduction, inlined)."""
    c = _SINE_TAYLOR
    z = x * x
    return x + x * z * (c[0] + z * (c[1] + z * (c[2] + z * (c[3] + z * (c[4] + z * (c[5] + z * (
        c[6] + z * (c[7] + z * (c[8] + z * c[9])))))))))


@njit(cache=True, inline="always")
def _profile(s, half, pi_t):
    """``sinusoidal_fraction`` with Δ_α/2 = ``half`` and π/Δ_α = ``pi_t`` given (a product per
    node instead of a division)."""
    if s <= -half:
        return 1.0
    if s >= half:
        return 0.0
    return 0.5 * (1.0 - _sine(s * pi_t))


@njit(cache=True)
def _index_range(centre, reach, h, offset, n, periodic):
    """First and last node index (unwrapped) within ``reach`` of ``centre`` on one axis.

    On a bounded axis the range stops at the last node inside the box; where the nodes sit on
    the walls themselves (offset 0: the wall-normal velocity), the two wall nodes are left out
    too: the boundary condition fixes their values, so a force there would never change the
    fluid and would only enter the particle's load (−∫f) as a spurious term growing like 1/Δt_k
    while a shell overlaps a wall."""
    lo = int(math.ceil((centre - reach) / h - offset))
    hi = int(math.floor((centre + reach) / h - offset))
    if not periodic:
        on_walls = 1 if offset == 0.0 else 0
        lo = max(lo, on_walls)
        hi = min(hi, n - 1 - on_walls)
    return lo, hi


@njit(cache=True)
def marker_capacity(centres, radii, thickness, h, offset, n, periodic):
    """Offsets (P + 1) of each particle's slot in the entry (and chord) buffers.

    A slot holds at most the nodes of the particle's bounding box, and at most the lattice points
    within the ball of radius R + Δ_α/2 grown by half a cell diagonal (in cell volumes); a chord
    has at least one entry, so the same slots serve the chords.

    centres, radii, h, offset, n, periodic: the particles and the node set (module docstring);
    ``thickness`` Δ_α.
    """
    P = centres.shape[0]
    out = np.zeros(P + 1, np.int64)
    for p in range(P):
        reach = radii[p] + 0.5 * thickness
        box = 1
        for a in range(3):
            lo, hi = _index_range(centres[p, a], reach, h, offset[a], n[a], periodic[a])
            box *= max(hi - lo + 1, 0)
        ball = 4.0 / 3.0 * math.pi * (reach / h + 0.8660254037844387) ** 3
        out[p + 1] = out[p] + min(box, int(ball) + 1)
    return out


@njit(cache=True)
def overlap_images(centres, cut, box, periodic):
    """For each particle p, the images of the grains q (p itself included, other images than its
    own) whose centre lies closer than cut_p + cut_q: CSR ``start`` (P + 1), ``shift`` (Q, 3) =
    x_q + image − x_p, ``reach`` (Q,) = cut_q. Each pair q >= p is tested once and listed for
    both grains; O(P²) pairs (fine for the few hundred grains of a box; a cell list would be the
    next step for thousands).

    ``centres`` (P, 3); ``cut`` (P,) each grain's reach R + Δ_α/2 (+ margin); ``box`` (3,) the
    period per axis and ``periodic`` (3,) which axes are periodic.
    """
    P = centres.shape[0]
    count = np.zeros(P, np.int64)
    lo = np.zeros(3, np.int64)
    hi = np.zeros(3, np.int64)
    d = np.empty(3)
    order = np.empty(3, np.int64)  # bounded axes first: the cheapest and most selective test
    t = 0
    for first in (True, False):
        for a in range(3):
            if (not periodic[a]) == first:
                order[t] = a
                t += 1
    start = np.zeros(P + 1, np.int64)
    shift = np.empty((0, 3))
    reach = np.empty(0)
    for sweep in range(2):
        if sweep == 1:
            for p in range(P):
                start[p + 1] = start[p] + count[p]
                count[p] = start[p]  # now the fill position
            shift = np.empty((start[P], 3))
            reach = np.empty(start[P])
        for p in range(P):
            for q in range(p, P):
                span = cut[p] + cut[q]
                skip = False
                for t in range(3):
                    a = order[t]
                    d[a] = centres[q, a] - centres[p, a]
                    lo[a] = hi[a] = 0
                    if not periodic[a]:
                        skip = abs(d[a]) >= span
                    elif 2.0 * span <= box[a]:  # only the nearest image can be close enough
                        lo[a] = hi[a] = -int(math.floor(d[a] / box[a] + 0.5))
                        skip = abs(d[a] + lo[a] * box[a]) >= span
                    else:
                        # candidate images, one wider each way, then trimmed by distance
                        lo[a] = int(math.ceil((-span - d[a]) / box[a])) - 1
                        hi[a] = int(math.floor((span - d[a]) / box[a])) + 1
                        while lo[a] <= hi[a] and abs(d[a] + lo[a] * box[a]) >= span:
                            lo[a] += 1
                        while hi[a] >= lo[a] and abs(d[a] + hi[a] * box[a]) >= span:
                            hi[a] -= 1
                        skip = lo[a] > hi[a]
                    if skip:
                        break
                if skip:
                    continue
                for i0 in range(lo[0], hi[0] + 1):
                    for i1 in range(lo[1], hi[1] + 1):
                        for i2 in range(lo[2], hi[2] + 1):
                            if q == p and i0 == 0 and i1 == 0 and i2 == 0:
                                continue
                            x = d[0] + i0 * box[0]
                            y = d[1] + i1 * box[1]
                            z = d[2] + i2 * box[2]
                            if x * x + y * y + z * z >= span * span:
                                continue
                            if sweep == 1:
                                m = count[p]
                                shift[m, 0], shift[m, 1], shift[m, 2] = x, y, z
                                reach[m] = cut[q]
                            count[p] += 1
                            if q != p:  # the same pair seen from q: the opposite shift
                                if sweep == 1:
                                    m = count[q]
                                    shift[m, 0], shift[m, 1], shift[m, 2] = -x, -y, -z
                                    reach[m] = cut[p]
                                count[q] += 1
    return start, shift, reach


@njit(cache=True, inline="always", error_model="numpy")
def _interpolation_weights(rx, ry, rz, dist, radius, h, exists0, exists1, exists2):
    """Geometric factors of U_I at one shell node (r, |r| = dist; ``exists_a``: the node has a
    neighbour on the fluid side of axis a): (β_0, β_1, β_2) and whether each axis is kept;
    β_a = 0 for an axis left out (R/|r| is ``_surface_scale``).

    U_I, the multidirectional linear interpolation of Ikeno & Kajishima (2007), is
    U_I = u_s + Σ_a β_a (ũ(x + σ_a h e_a) − u_s), u_s the rigid velocity at the surface point
    x_p + R n (n = r/|r|, σ_a = sign r_a). Along each axis a it runs between u_s (at the normal
    distance s = |r| − R behind the node) and the predictor at the next node on the fluid side
    (at normal distance s + h|n_a|)::

        U_a = u_s + (ũ(x + σ_a h e_a) − u_s) s / (s + h |n_a|)

    blended with the weights n_a² of the outward normal: β_a = n_a² c_a / Σ n_b²,
    c_a = s/(s + h|n_a|). Exact for a field linear in the normal distance that equals u_s on a
    plane surface. Axes whose fluid node lies less than h|n_a|/2 outside the surface (deep
    nodes, where 1 − α ≈ 0) or does not exist (a wall) are left out; with none, U_I = u_s.
    Selects, no branches (the row loop of ``fill_markers`` vectorises); ``error_model="numpy"``
    drops numba's division-by-zero test, the one obstacle (|r| = 0 gives zeros by a select).
    """
    # two divisions per node: 1/|r|, and one reciprocal for the three c_a and the
    # normalisation, β_a = n_a² s Π_{b≠a}(s + h|n_b|) / (Π_b (s + h|n_b|) Σ n_b²)
    inv_dist = 1.0 / dist
    s = dist - radius
    h_dist = h * inv_dist
    w0, d0, keep0 = _axis_weight(rx, h_dist, s, exists0)
    w1, d1, keep1 = _axis_weight(ry, h_dist, s, exists1)
    w2, d2, keep2 = _axis_weight(rz, h_dist, s, exists2)
    weight = w0 + w1 + w2
    common = s / (d0 * d1 * d2 * (weight if weight > 0.0 else 1.0))  # all w_a = 0 if not
    off = dist != 0.0
    return ((w0 * (d1 * d2 * common) if off else 0.0), (w1 * (d0 * d2 * common) if off else 0.0),
            (w2 * (d0 * d1 * common) if off else 0.0), keep0 & off, keep1 & off, keep2 & off)


@njit(cache=True, inline="always", error_model="numpy")
def _surface_scale(rx, ry, rz, radius):
    """R/|r| (0 at the centre), so that x_p + (R/|r|) r is the surface point of U_I."""
    dist = math.sqrt(rx * rx + ry * ry + rz * rz)
    return radius * (1.0 / dist) if dist != 0.0 else 0.0


@njit(cache=True, inline="always")
def _axis_weight(ra, h_dist, s, exists):
    """(h² n_a², s + h|n_a|, kept) of one axis of ``_interpolation_weights`` (``h_dist`` =
    h/|r|); (0, 1, False) if the axis is left out."""
    reach = abs(ra) * h_dist
    keep = (reach != 0.0) & (s + reach >= 0.5 * reach) & exists
    return (reach * reach if keep else 0.0), (s + reach if keep else 1.0), keep


@njit(cache=True, inline="always")
def _neighbour_offset(w, step, n, periodic, stride):
    """Flat offset of the node ``step`` (±1) away along one axis from wrapped index ``w``
    (wrapped on a periodic axis) and whether it exists."""
    q = w + step
    if periodic:
        q += n * ((q < 0) - (q >= n))
        return (q - w) * stride, True
    return step * stride, 0 <= q < n


@njit(cache=True, inline="always")
def _shell_neighbours(code, wk, off0, off1, n2, periodic2):
    """Flat offsets (o_0, o_1, o_2) of a shell node's fluid-side neighbours from its ``code``
    (bit a: axis a kept; bit 3: r_z > 0), its wrapped z index ``wk`` and the chord's offsets
    ``off0``/``off1`` of the x and y neighbours; 0 (the node itself) for an axis left out."""
    o2 = _neighbour_offset(wk, 1 if code & 8 else -1, n2, periodic2, 1)[0]
    return (off0 if code & 1 else 0), (off1 if code & 2 else 0), (o2 if code & 4 else 0)


@njit(cache=True, inline="always")
def _chord_offsets(wi, wj, rx, ry, n, periodic, shape):
    """Flat offsets of the x and y fluid-side neighbours of a chord's nodes (r_x, r_y are the
    chord's) and whether they exist."""
    off0, exists0 = _neighbour_offset(wi, 1 if rx > 0.0 else -1, n[0], periodic[0], shape[1] * shape[2])
    off1, exists1 = _neighbour_offset(wj, 1 if ry > 0.0 else -1, n[1], periodic[1], shape[2])
    return off0, off1, exists0, exists1


@njit(cache=True, inline="always", error_model="numpy")
def _row_shell(rx, ry, k_lo, count, o2, h, cz, radius, half_t, pi_t, exists0, exists1, n2,
               periodic2, alpha, b0, b1, b2, keep):
    """α_p and the ``_interpolation_weights`` of the ``count`` nodes k_lo, k_lo + 1, ... of one
    row (x_i, y_j) into the row buffers; ``keep`` = kept axes (bits 0–2) and r_z > 0 (bit 3),
    the neighbour code of ``_shell_neighbours``.
    No branch in the loop, so it vectorises (the profile is a select too: the values of
    ``_profile``)."""
    for t in range(count):
        k = k_lo + t
        rz = (k + o2) * h - cz
        dist = math.sqrt(rx * rx + ry * ry + rz * rz)
        sd = dist - radius
        inside = 0.5 * (1.0 - _sine(sd * pi_t))
        alpha[t] = 1.0 if sd <= -half_t else (0.0 if sd >= half_t else inside)
        up = rz > 0.0
        q = k + (1 if up else -1)
        exists2 = periodic2 | ((q >= 0) & (q < n2))
        b0[t], b1[t], b2[t], keep0, keep1, keep2 = _interpolation_weights(
            rx, ry, rz, dist, radius, h, exists0, exists1, exists2)
        keep[t] = np.int64(keep0) | (np.int64(keep1) << 1) | (np.int64(keep2) << 2) | (np.int64(up) << 3)


@njit(cache=True, parallel=True, error_model="numpy")
def fill_markers(centres, radii, thickness, h, offset, n, periodic, shape, image_start, image_shift,
                 image_reach, slot, chunks, rows, row_entry, row_shell, row_range, row_shared, weight,
                 shell, code, kind):
    """Chords and entries of every particle into its slot (``marker_capacity``), in parallel.

    Per particle the nodes are visited row by row (i, then j) and, along z, only the k of the
    row inside the ball of radius R + Δ_α/2. ``_row_shell`` evaluates the profile and the
    ``_interpolation_weights`` of the whole row at once (a vectorised loop); then the nodes
    deeper than R − Δ_α/2 (less ``DEEP_MARGIN``) form the chord's deep run with α_p = 1, and
    the other (shell) nodes with α_p > 0 take their profile value and the particle's next shell
    slot: (α_p, R/|r|, β_0, β_1, β_2) in ``shell``, the neighbour code in ``code``. An entry
    within reach of one of the particle's ``overlap_images`` (plus ``OVERLAP_MARGIN``) is
    marked CANDIDATE, and its chord in ``row_shared``. ``chunks``: the particle range of each
    thread (``nodes.balanced_chunks``).

    In: centres, radii, ``thickness`` Δ_α, the node set h, offset, n, periodic and the array
    ``shape``; ``image_start``, ``image_shift``, ``image_reach`` (``overlap_images``); ``slot``
    (P + 1) the slot offsets (``marker_capacity``); chunks. Out (filled): the markers rows,
    row_entry, row_shell, row_range, row_shared, weight, shell, code, kind.
    """
    half_t = 0.5 * thickness
    pi_t = math.pi / thickness
    inv_h = 1.0 / h  # chord ends: a node just outside the ball (α_p = 0) or deep chord is harmless
    n2, periodic2, o2 = n[2], periodic[2], offset[2]
    for chunk in prange(chunks.shape[0] - 1):  # one per thread, about equal work
        for p in range(chunks[chunk], chunks[chunk + 1]):
            radius = radii[p]
            reach = radius + half_t
            cx, cy, cz = centres[p, 0], centres[p, 1], centres[p, 2]
            lo0, hi0 = _index_range(cx, reach, h, offset[0], n[0], periodic[0])
            lo1, hi1 = _index_range(cy, reach, h, offset[1], n[1], periodic[1])
            lo2, hi2 = _index_range(cz, reach, h, o2, n2, periodic2)
            reach2 = reach * reach
            deep = radius - half_t - DEEP_MARGIN * h  # nodes this close to the centre have α_p = 1
            i_first, i_stop = image_start[p], image_start[p + 1]
            near_x = np.empty(i_stop - i_first, np.int64)
            near_z = np.empty(i_stop - i_first)
            near_left = np.empty(i_stop - i_first)
            span = max(hi2 - lo2 + 1, 0) + ROW_BLOCK  # the row buffers of _row_shell
            alpha = np.empty(span)
            b0, b1, b2 = np.empty(span), np.empty(span), np.empty(span)
            keep = np.empty(span, np.int64)
            e = slot[p]
            sh = slot[p]  # next shell slot
            row = slot[p]
            row_range[p, 0] = row
            for i in range(lo0, hi0 + 1):
                rx = (i + offset[0]) * h - cx
                wi = i % n[0] if periodic[0] else i
                near_i = 0  # the images the plane x_i crosses
                for q in range(i_first, i_stop):
                    if abs(rx - image_shift[q, 0]) < image_reach[q]:
                        near_x[near_i] = q
                        near_i += 1
                for j in range(lo1, hi1 + 1):
                    ry = (j + offset[1]) * h - cy
                    left = reach2 - rx * rx - ry * ry
                    if left < 0.0:
                        continue
                    wj = j % n[1] if periodic[1] else j
                    exists0, exists1 = _chord_offsets(wi, wj, rx, ry, n, periodic, shape)[2:]
                    half = math.sqrt(left)
                    k_lo = max(lo2, int(math.ceil((cz - half) * inv_h - o2)))
                    k_hi = min(hi2, int(math.floor((cz + half) * inv_h - o2)))
                    deep_lo, deep_hi = k_hi + 1, k_hi
                    inner = deep * deep - rx * rx - ry * ry
                    if deep > 0.0 and inner > 0.0:
                        chord = math.sqrt(inner)
                        deep_lo = int(math.ceil((cz - chord) * inv_h - o2))
                        deep_hi = int(math.floor((cz + chord) * inv_h - o2))
                    near = 0  # the images the row (x_i, y_j) crosses
                    for t in range(near_i):
                        q = near_x[t]
                        ex = rx - image_shift[q, 0]
                        ey = ry - image_shift[q, 1]
                        cut = image_reach[q]
                        lq = cut * cut - ex * ex - ey * ey
                        if lq > 0.0:
                            near_z[near] = image_shift[q, 2]
                            near_left[near] = lq
                            near += 1
                    count = (k_hi - k_lo + ROW_BLOCK) // ROW_BLOCK * ROW_BLOCK  # no scalar remainder
                    _row_shell(rx, ry, k_lo, count, o2, h, cz, radius, half_t, pi_t, exists0, exists1,
                               n2, periodic2, alpha, b0, b1, b2, keep)
                    wk = k_lo % n2 if periodic2 else k_lo
                    row_first = row
                    length = 0  # of the open chord (row − 1); 0: none open
                    for k in range(k_lo, k_hi + 1):
                        if k > k_lo:
                            wk += 1
                            if wk == n2:  # the periodic seam: wrapped k restarts at 0
                                wk = 0
                                length = 0
                        t = k - k_lo
                        in_deep = deep_lo <= k <= deep_hi
                        a_p = 1.0 if in_deep else alpha[t]
                        if a_p <= 0.0:
                            length = 0
                            continue
                        if length == 0:
                            rows[row, 0], rows[row, 1], rows[row, 2] = i, j, k
                            rows[row, 4], rows[row, 5], rows[row, 6] = wi, wj, wk
                            # the deep k range relative to k0, clipped to the chord after the row
                            rows[row, 7], rows[row, 8] = deep_lo - k, deep_hi + 1 - k
                            row_entry[row] = e
                            row_shell[row] = sh
                            row_shared[row] = 0
                            row += 1
                        if not in_deep:
                            rz = (k + o2) * h - cz
                            shell[sh, 0], shell[sh, 1] = a_p, _surface_scale(rx, ry, rz, radius)
                            shell[sh, 2], shell[sh, 3], shell[sh, 4] = b0[t], b1[t], b2[t]
                            code[sh] = keep[t]
                            sh += 1
                        length += 1
                        weight[e] = a_p
                        rz = (k + o2) * h - cz
                        flag = SINGLE
                        for u in range(near):
                            ez = rz - near_z[u]
                            if ez * ez < near_left[u]:
                                flag = CANDIDATE
                                row_shared[row - 1] = 1
                                break
                        kind[e] = flag
                        e += 1
                    # lengths, and the deep runs [d0, d1) clipped to the chords (the deep k range is
                    # an interval, so a chord's deep entries are consecutive)
                    for c in range(row_first, row):
                        end = row_entry[c + 1] if c + 1 < row else e
                        length = end - row_entry[c]
                        rows[c, 3] = length
                        d0 = min(max(rows[c, 7], 0), length)
                        rows[c, 7] = d0
                        rows[c, 8] = min(max(rows[c, 8], d0), length)
            row_range[p, 1] = row


@njit(cache=True, inline="always")
def _chord_start(rows, c, ghost, shape):
    """Wrapped (i, j, k0) of chord ``c`` and the flat index of its first node."""
    wi, wj, wk = rows[c, 4], rows[c, 5], rows[c, 6]
    node = ((wi + ghost[0]) * shape[1] + wj + ghost[1]) * shape[2] + wk + ghost[2]
    return wi, wj, wk, node


@njit(cache=True, inline="always")
def _shell_slot(rows, row_shell, c, t):
    """Shell slot of entry ``t`` of chord ``c``, or −1 for an entry of its deep run."""
    d0, d1 = rows[c, 7], rows[c, 8]
    if t < d0:
        return row_shell[c] + t
    if t >= d1:
        return row_shell[c] + t - (d1 - d0)
    return -1


@njit(cache=True)
def resolve_shared(centres, radii, h, offset, n, periodic, ghost, shape, rows, row_entry,
                   row_shell, row_range, row_shared, weight, shell, code, kind, count, raw):
    """Turn the CANDIDATE entries into SINGLE or SHARED (serial; candidates are few).

    Counts the entries and sums α_p of each candidate node in ``count``/``raw`` (flat, zero on
    entry and left zero). Returns the shared list in entry order: particle, flat node, r, the
    interpolation factors (R/|r|, β_0, β_1, β_2) and neighbour offsets (zero where α_p = 1),
    ``share`` = α_p / Σ_q α_q and ``total`` = min(1, Σ_q α_q). ``row_shared`` ends up 1
    exactly for the chords holding SHARED entries.

    In: centres, radii, the node set h, offset, n, periodic, ghost, shape and its markers
    (rows, row_entry, row_shell, row_range, row_shared, weight, shell, code, kind; ``kind`` and
    ``row_shared`` are updated); ``count`` (int32) and ``raw`` (float) flat arrays of ``shape``.
    """
    P = row_range.shape[0]
    candidates = 0
    for p in range(P):
        for c in range(row_range[p, 0], row_range[p, 1]):
            if row_shared[c] == 0:
                continue
            node = _chord_start(rows, c, ghost, shape)[3]
            for t in range(rows[c, 3]):
                e = row_entry[c] + t
                if kind[e] == CANDIDATE:
                    count[node + t] += 1
                    raw[node + t] += weight[e]
                    candidates += 1
    part = np.empty(candidates, np.int64)
    node_of = np.empty(candidates, np.int64)
    r = np.empty((candidates, 3))
    geometry = np.zeros((candidates, 4))
    offsets = np.zeros((candidates, 3), np.int32)
    share = np.empty(candidates)
    total = np.empty(candidates)
    s = 0
    for p in range(P):
        for c in range(row_range[p, 0], row_range[p, 1]):
            if row_shared[c] == 0:
                continue
            wi, wj, wk, node = _chord_start(rows, c, ghost, shape)
            rx = (rows[c, 0] + offset[0]) * h - centres[p, 0]
            ry = (rows[c, 1] + offset[1]) * h - centres[p, 1]
            off0, off1 = _chord_offsets(wi, wj, rx, ry, n, periodic, shape)[:2]
            has_shared = 0
            for t in range(rows[c, 3]):
                e = row_entry[c] + t
                if kind[e] != CANDIDATE:
                    continue
                q = node + t
                if count[q] == 1:
                    kind[e] = SINGLE
                    count[q] = 0
                    raw[q] = 0.0
                    continue
                kind[e] = SHARED
                has_shared = 1
                part[s], node_of[s] = p, q
                rz = (rows[c, 2] + t + offset[2]) * h - centres[p, 2]
                r[s, 0], r[s, 1], r[s, 2] = rx, ry, rz
                slot = _shell_slot(rows, row_shell, c, t)
                if weight[e] < 1.0:  # then a shell entry
                    for b in range(4):
                        geometry[s, b] = shell[slot, b + 1]
                    offsets[s, 0], offsets[s, 1], offsets[s, 2] = _shell_neighbours(
                        code[slot], wk + t, off0, off1, n[2], periodic[2])
                share[s] = weight[e] / raw[q]
                total[s] = min(1.0, raw[q])
                s += 1
            row_shared[c] = has_shared
    for m in range(s):
        count[node_of[m]] = 0
        raw[node_of[m]] = 0.0
    return part[:s], node_of[:s], r[:s], geometry[:s], offsets[:s], share[:s], total[:s]


@njit(cache=True)
def particle_entries(rows, row_entry, row_range):
    """Number of entries of each particle (``rows``, ``row_entry``, ``row_range``: the markers)."""
    P = row_range.shape[0]
    out = np.zeros(P, np.int64)
    for p in range(P):
        first, stop = row_range[p, 0], row_range[p, 1]
        if stop > first:
            out[p] = row_entry[stop - 1] + rows[stop - 1, 3] - row_entry[first]
    return out


@njit(cache=True)
def expand_entries(centres, h, offset, ghost, shape, rows, row_entry, row_range, weight):
    """Every entry as flat arrays in entry order: wrapped ``idx`` (M, 3), ``node`` (flat),
    ``part``, ``alpha`` (α_p), ``r`` (M, 3) (for inspection, tests and the solid fraction).
    In: centres, the node set's h, offset, ghost, shape and its markers rows, row_entry,
    row_range, weight."""
    P = row_range.shape[0]
    M = 0
    for p in range(P):
        for c in range(row_range[p, 0], row_range[p, 1]):
            M += rows[c, 3]
    idx = np.empty((M, 3), np.int64)
    node = np.empty(M, np.int64)
    part = np.empty(M, np.int64)
    alpha = np.empty(M)
    r = np.empty((M, 3))
    m = 0
    for p in range(P):
        for c in range(row_range[p, 0], row_range[p, 1]):
            wi, wj, wk, first = _chord_start(rows, c, ghost, shape)
            for t in range(rows[c, 3]):
                idx[m, 0], idx[m, 1], idx[m, 2] = wi, wj, wk + t
                node[m] = first + t
                part[m] = p
                alpha[m] = weight[row_entry[c] + t]
                r[m, 0] = (rows[c, 0] + offset[0]) * h - centres[p, 0]
                r[m, 1] = (rows[c, 1] + offset[1]) * h - centres[p, 1]
                r[m, 2] = (rows[c, 2] + t + offset[2]) * h - centres[p, 2]
                m += 1
    return idx, node, part, alpha, r


@njit(cache=True)
def add_fraction(node, alpha, out):
    """Σ_p α_p at the listed nodes of the flat array ``out`` (serial: nodes may repeat):
    ``node`` the flat node and ``alpha`` the α_p of each entry (``expand_entries``)."""
    for m in range(node.shape[0]):
        out[node[m]] += alpha[m]


@njit(cache=True, inline="always")
def _rigid_velocity(velocity, omega, p, c, rx, ry, rz):
    """Component c of u_p + ω_p × r."""
    if c == 0:
        return velocity[p, 0] + omega[p, 1] * rz - omega[p, 2] * ry
    if c == 1:
        return velocity[p, 1] + omega[p, 2] * rx - omega[p, 0] * rz
    return velocity[p, 2] + omega[p, 0] * ry - omega[p, 1] * rx


@njit(cache=True, inline="always")
def _interpolated_velocity(field, node, o0, o1, o2, rx, ry, rz, scale, b0, b1, b2,
                           velocity, omega, p, c):
    """U_I = u_s + Σ_a β_a (ũ(x + σ_a h e_a) − u_s) at one shell node (flat ``node``) from its
    factors (R/|r|, β_0, β_1, β_2) and neighbour offsets (o_0, o_1, o_2)
    (``_interpolation_weights``); u_s = u_p + ω_p × (R/|r|) r. No branch: a left-out axis has
    β_a = 0 and o_a = 0 and adds 0 · (ũ(x) − u_s), a zero that leaves the sum's value as is."""
    us = _rigid_velocity(velocity, omega, p, c, scale * rx, scale * ry, scale * rz)
    value = us + b0 * (field[node + o0] - us)
    value += b1 * (field[node + o1] - us)
    value += b2 * (field[node + o2] - us)
    return value


@njit(cache=True, inline="always")
def _increment_weight(a, cap):
    """The leading factor of eq. (3) at a node of α = ``a``: α itself (``cap`` = 1, the paper),
    none (``cap`` = 0, the converged forcing's full increment) or α/cap, at most 1
    (0 < ``cap`` < 1: the nodes of α >= cap take the whole slip, the outer shell a part)."""
    if cap == 1.0:
        return a
    if cap == 0.0:
        return 1.0
    return min(1.0, a / cap)


@njit(cache=True, inline="always", error_model="numpy")
def _shell_force(field, q, rx, ry, rz, radius, shell, code, s, wk, off0, off1, n2, periodic2,
                 velocity, omega, p, c, inv_dt, cap):
    """f of eq. (3) at the shell entry of shell slot ``s`` (α = α_p, wrapped z index ``wk``,
    the chord's neighbour offsets ``off0``/``off1``):
    w (α (u_p + ω_p × r) + (1 − α) U_I − ũ) / Δt_k, w = ``_increment_weight(α, cap)``."""
    a = shell[s, 0]
    o0, o1, o2 = _shell_neighbours(code[s], wk, off0, off1, n2, periodic2)
    target = _rigid_velocity(velocity, omega, p, c, rx, ry, rz)
    interpolated = _interpolated_velocity(field, q, o0, o1, o2, rx, ry, rz, shell[s, 1],
                                          shell[s, 2], shell[s, 3], shell[s, 4], velocity, omega,
                                          p, c)
    target = a * target + (1.0 - a) * interpolated
    return _increment_weight(a, cap) * (target - field[q]) * inv_dt


@njit(cache=True, inline="always")
def _add_force(force, q, f, cell_volume, rx, ry, rz, total, m0, m1, m2):
    """force[q] += f; the particle's running sums ∫f and ∫f ⊗ r of the three chords' kernels."""
    force[q] += f
    fv = f * cell_volume
    return total + fv, m0 + fv * rx, m1 + fv * ry, m2 + fv * rz


@njit(cache=True)
def _add_particle_sums(p, c, total, m0, m1, m2, integral, angular, moment):
    """integral[p, c] += total, moment[p, c, :] += m and angular[p] += (Σ r × (v e_c)) from m."""
    integral[p, c] += total
    moment[p, c, 0] += m0
    moment[p, c, 1] += m1
    moment[p, c, 2] += m2
    if c == 0:
        angular[p, 1] += m2
        angular[p, 2] -= m1
    elif c == 1:
        angular[p, 2] += m0
        angular[p, 0] -= m2
    else:
        angular[p, 0] += m1
        angular[p, 1] -= m0


@njit(cache=True, parallel=True, error_model="numpy")
def ibm_forcing(field, component, centres, radii, h, offset, n, periodic, ghost, shape, chunks,
                rows, row_entry, row_shell, row_range, row_shared, shell, code, kind,
                sh_part, sh_node, sh_r, sh_interp, sh_neighbour, sh_share, sh_total,
                velocity, omega, dt, cap, cell_volume, scratch, force, sum_force, sum_torque,
                sum_moment):
    """IBM body force of eq. (3) on one velocity component (flat arrays), added into ``force``.

    f = α (U_d − ũ) / Δt_k,  U_d = α (u_p + ω_p × r) + (1 − α) U_I,  α = min(1, Σ_p α_p),
    ũ = ``field`` (the predictor), Δt_k = ``dt`` the RK substep length, U_I from
    ``_interpolated_velocity`` with the shell factors of the build. ``cap`` sets the leading
    factor (``_increment_weight``): 1 is eq. (3); 0 leaves it out, f = (U_d − ũ)/Δt_k, the
    converged forcing's ``increment = "full"`` (same fixed point ũ = U_d, reached at every node
    in one increment instead of at the rate α); between them α/cap, at most 1 (``"capped"``).
    Each grain's share of f is summed into ``sum_force`` (∫f), ``sum_torque`` (∫r×f) and
    ``sum_moment`` (∫f⊗r).

    SINGLE entries (α = α_p): in parallel over particles, each chord in three loops without
    per-entry branches (shell, deep run with α = 1 and U_d = u_p + ω_p × r, shell), summed in
    entry order. SHARED entries (the ``sh_*`` list): serially afterwards; U_d is the
    share-weighted (α_p/Σα) mean of the grains' targets, built in ``scratch`` (a zeroed flat
    array of the field's size, left zeroed), and f is shared among the grains in the same
    proportions.

    field       the predictor ũ of velocity component ``component`` (0: u on the x faces, 1: v
                on the y faces, 2: w on the z faces), flat, ghosts included; ``force`` likewise
    centres, radii, h, offset, n, periodic, ghost, shape, chunks and the markers rows ... kind
                of that component's node set (module docstring)
    sh_part, sh_node, sh_r, sh_interp, sh_neighbour, sh_share, sh_total
                the shared list (``resolve_shared``, ``nodes.SharedEntries``)
    velocity, omega (P, 3)   u_p and ω_p;  ``dt`` Δt_k;  ``cap`` the leading factor's form
    cell_volume h³;  scratch  a zeroed flat array of the field's size
    sum_force (P, 3), sum_torque (P, 3), sum_moment (P, 3, 3)   added into
    """
    inv_dt = 1.0 / dt  # a product per entry instead of a division
    for chunk in prange(chunks.shape[0] - 1):  # one per thread, about equal work
        for p in range(chunks[chunk], chunks[chunk + 1]):
            total = m0 = m1 = m2 = 0.0
            radius = radii[p]
            for c in range(row_range[p, 0], row_range[p, 1]):
                wi, wj, wk, node = _chord_start(rows, c, ghost, shape)
                rx = (rows[c, 0] + offset[0]) * h - centres[p, 0]
                ry = (rows[c, 1] + offset[1]) * h - centres[p, 1]
                off0, off1 = _chord_offsets(wi, wj, rx, ry, n, periodic, shape)[:2]
                k0, length, d0, d1 = rows[c, 2], rows[c, 3], rows[c, 7], rows[c, 8]
                e0, s0 = row_entry[c], row_shell[c]
                ahead = c + PREFETCH_CHORDS
                if ahead < row_range[p, 1]:
                    q = _chord_start(rows, ahead, ghost, shape)[3]
                    last = q + rows[ahead, 3] - 1
                    _prefetch(field, q)
                    _prefetch(field, last)
                    _prefetch(force, q)
                    _prefetch(force, last)
                    _prefetch(field, q + shape[1] * shape[2])  # the x neighbours of U_I
                    _prefetch(field, q - shape[1] * shape[2])
                check = row_shared[c] != 0  # SHARED entries are skipped here
                for t in range(d0):
                    if check and kind[e0 + t] == SHARED:
                        continue
                    rz = (k0 + t + offset[2]) * h - centres[p, 2]
                    f = _shell_force(field, node + t, rx, ry, rz, radius, shell, code, s0 + t,
                                     wk + t, off0, off1, n[2], periodic[2], velocity, omega, p,
                                     component, inv_dt, cap)
                    total, m0, m1, m2 = _add_force(force, node + t, f, cell_volume, rx, ry, rz,
                                                   total, m0, m1, m2)
                for t in range(d0, d1):
                    if check and kind[e0 + t] == SHARED:
                        continue
                    rz = (k0 + t + offset[2]) * h - centres[p, 2]
                    target = _rigid_velocity(velocity, omega, p, component, rx, ry, rz)
                    f = (target - field[node + t]) * inv_dt
                    total, m0, m1, m2 = _add_force(force, node + t, f, cell_volume, rx, ry, rz,
                                                   total, m0, m1, m2)
                s1 = s0 - (d1 - d0)
                for t in range(d1, length):
                    if check and kind[e0 + t] == SHARED:
                        continue
                    rz = (k0 + t + offset[2]) * h - centres[p, 2]
                    f = _shell_force(field, node + t, rx, ry, rz, radius, shell, code, s1 + t,
                                     wk + t, off0, off1, n[2], periodic[2], velocity, omega, p,
                                     component, inv_dt, cap)
                    total, m0, m1, m2 = _add_force(force, node + t, f, cell_volume, rx, ry, rz,
                                                   total, m0, m1, m2)
            _add_particle_sums(p, component, total, m0, m1, m2, sum_force, sum_torque, sum_moment)
    S = sh_part.shape[0]
    for s in range(S):
        p = sh_part[s]
        rx, ry, rz = sh_r[s, 0], sh_r[s, 1], sh_r[s, 2]
        target = _rigid_velocity(velocity, omega, p, component, rx, ry, rz)
        a_tot = sh_total[s]
        if a_tot < 1.0:
            interpolated = _interpolated_velocity(
                field, sh_node[s], sh_neighbour[s, 0], sh_neighbour[s, 1], sh_neighbour[s, 2],
                rx, ry, rz, sh_interp[s, 0], sh_interp[s, 1], sh_interp[s, 2], sh_interp[s, 3],
                velocity, omega, p, component)
            target = a_tot * target + (1.0 - a_tot) * interpolated
        scratch[sh_node[s]] += sh_share[s] * target
    for s in range(S):
        q = sh_node[s]
        f = sh_share[s] * _increment_weight(sh_total[s], cap) * (scratch[q] - field[q]) * inv_dt
        force[q] += f
        fv = f * cell_volume
        _add_particle_sums(sh_part[s], component, fv, fv * sh_r[s, 0], fv * sh_r[s, 1],
                           fv * sh_r[s, 2], sum_force, sum_torque, sum_moment)
    for s in range(S):
        scratch[sh_node[s]] = 0.0


@njit(cache=True, parallel=True)
def add_field_moments(field, component, centres, h, offset, ghost, shape, chunks,
                      rows, row_entry, row_range, weight, shares, kind, sh_part, sh_share,
                      cell_volume, integral, angular, moment):
    """Weighted integrals of one velocity component (flat ``field``) over each particle.

    integral[p, c] += Σ w u_c h³,  angular[p] += Σ w r × (u_c e_c) h³,
    moment[p, c, j] += Σ w u_c r_j h³, with the per-entry weight w = α_p (``weight``): applied
    to (u^k − u^{k−1})/Δt_k they give the rate of change of the fluid momentum inside the
    particle (eqs. 6–7, Kempe & Fröhlich 2012). With ``shares`` w is instead the grain's share
    of its node's body force: 1 on a SINGLE entry, α_p/Σα on a SHARED one (``sh_share``), as
    the forcing splits it (``ibm_forcing``); applied to a force field they give each grain's
    ∫f, ∫r × f, ∫f ⊗ r. In parallel over particles (each sums its own entries, SINGLE and
    SHARED, in entry order).

    field      velocity component ``component`` (u on the x faces, v on the y faces, w on the
               z faces; or a force on them), flat, ghosts included
    centres, h, offset, ghost, shape, chunks, rows, row_entry, row_range, weight, kind: its
               node set and markers (module docstring); ``sh_part``, ``sh_share``: the shared
               list (``resolve_shared``; in entry order, so particle p's SHARED entries start
               where ``sh_part`` reaches p); cell_volume h³
    integral (P, 3), angular (P, 3), moment (P, 3, 3): added into
    """
    for chunk in prange(chunks.shape[0] - 1):  # one per thread, about equal work
        for p in range(chunks[chunk], chunks[chunk + 1]):
            total = m0 = m1 = m2 = 0.0
            s = np.searchsorted(sh_part, p)  # the particle's first SHARED entry
            for c in range(row_range[p, 0], row_range[p, 1]):
                node = _chord_start(rows, c, ghost, shape)[3]
                rx = (rows[c, 0] + offset[0]) * h - centres[p, 0]
                ry = (rows[c, 1] + offset[1]) * h - centres[p, 1]
                k0 = rows[c, 2]
                e0 = row_entry[c]
                ahead = c + PREFETCH_CHORDS
                if ahead < row_range[p, 1]:
                    q = _chord_start(rows, ahead, ghost, shape)[3]
                    _prefetch(field, q)
                    _prefetch(field, q + rows[ahead, 3] - 1)
                for t in range(rows[c, 3]):
                    rz = (k0 + t + offset[2]) * h - centres[p, 2]
                    if not shares:
                        w = weight[e0 + t]
                    elif kind[e0 + t] == SHARED:
                        w = sh_share[s]
                        s += 1
                    else:
                        w = 1.0
                    v = w * field[node + t] * cell_volume
                    total += v
                    m0 += v * rx
                    m1 += v * ry
                    m2 += v * rz
            _add_particle_sums(p, component, total, m0, m1, m2, integral, angular, moment)


@njit(cache=True, inline="always")
def _listed_nodes(rows, row_range, ghost, shape, mark):
    """The flat node of every entry (entry order: a SHARED node once per grain), each marked
    mark[node] = 1."""
    count = 0
    for p in range(row_range.shape[0]):
        for c in range(row_range[p, 0], row_range[p, 1]):
            count += rows[c, 3]
    nodes = np.empty(count, np.int64)
    m = 0
    for p in range(row_range.shape[0]):
        for c in range(row_range[p, 0], row_range[p, 1]):
            node = _chord_start(rows, c, ghost, shape)[3]
            for t in range(rows[c, 3]):
                nodes[m] = node + t
                mark[node + t] = 1
                m += 1
    return nodes


@njit(cache=True, inline="always")
def _drop_unmarked(force, kept, mark):
    """force[q] = 0 at the nodes q of ``kept`` left unmarked."""
    for q in kept:
        if mark[q] == 0:
            force[q] = 0.0


@njit(cache=True, inline="always")
def _upper(i, n, periodic):
    """Index of the upper face of cell ``i`` along an axis of ``n`` cells (wrapped if periodic)."""
    return 0 if (periodic and i + 1 == n) else i + 1


@njit(cache=True, inline="always")
def _root(parent, x):
    """The root of ``x`` in the union-find forest ``parent`` (path halving)."""
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


@njit(cache=True, inline="always")
def _join(parent, a, b):
    """Join the sets of ``a`` and ``b``, the smaller root the new one."""
    ra, rb = _root(parent, a), _root(parent, b)
    if ra < rb:
        parent[rb] = ra
    elif rb < ra:
        parent[ra] = rb


@njit(cache=True)
def _highest_row(rows, row_range):
    """The highest wrapped row j of the chords (−1 if none): for the u and w markers the row of
    cells, for the v markers that of the cells above their faces."""
    highest = -1
    for p in range(row_range.shape[0]):
        for c in range(row_range[p, 0], row_range[p, 1]):
            highest = max(highest, rows[c, 5])
    return highest


@njit(cache=True)
def _enclosed_fluid(cells, periodic, ghost, shape, highest, mark_u, mark_v, mark_w, parent, size,
                    flags):
    """flags[cell] = 1 for every cell outside the largest component of the cells connected
    through faces that carry no entry (``mark_c`` 0; a wall face connects nothing): the grains'
    insides and the pores the forced faces close. Such a component's divergence is fixed by
    the targets on its faces, which need not sum to zero (U_d blends U_I into the shell), so
    the projection must leave it there (docs/ibm.md "The converged forcing").

    One pass over the cells in memory order joins each cell to its lower x, y and z neighbours
    through unforced faces (union-find in ``parent``, int32; ``size`` int64; both one longer
    than ``cells``' size, any contents), then the periodic seams. Only the rows of y up to
    ``highest``, the highest with a forced face (a y face: the cell above it), are visited: the rows
    above have none, so they are one slab of fluid (one more set), joined by every cell below
    whose upper face is unforced. Every root is its set's smallest index, so parent[b] <= b
    and one ascending pass flattens the forest. A cell joined to its lower z neighbour skips
    the x or y join that neighbour already made (both neighbours in one run along z): in open
    fluid one join per run, not per cell. Returns the number of cells flagged."""
    n0, n1, n2 = cells[0], cells[1], cells[2]
    band = min(n1, highest + 1) if not periodic[1] else n1
    rows = band * n2  # band-local index b = (i band + j) n2 + k
    count = n0 * rows
    slab = count  # the set of the rows above the band, if any
    parent[slab] = slab
    w_row, w_plane = shape[2, 2], shape[2, 1] * shape[2, 2]  # w index steps of j and i
    to_slab = band < n1
    for i in range(n0):
        for j in range(band):
            qu = ((i + ghost[0, 0]) * shape[0, 1] + j + ghost[0, 1]) * shape[0, 2] + ghost[0, 2]
            qv = ((i + ghost[1, 0]) * shape[1, 1] + j + ghost[1, 1]) * shape[1, 2] + ghost[1, 2]
            qw = ((i + ghost[2, 0]) * shape[2, 1] + j + ghost[2, 1]) * shape[2, 2] + ghost[2, 2]
            b0 = i * rows + j * n2
            top = to_slab and j + 1 == band  # its upper face: no forced face is above the band
            x_open = y_open = False  # the previous cell's lower x and y faces unforced
            for k in range(n2):
                b = b0 + k
                z_open = k > 0 and mark_w[qw + k] == 0
                parent[b] = parent[b - 1] if z_open else b  # b is still a set of its own
                x_was, y_was = x_open, y_open
                x_open = i > 0 and mark_u[qu + k] == 0
                y_open = j > 0 and mark_v[qv + k] == 0
                if x_open and not (z_open and x_was and mark_w[qw - w_plane + k] == 0):
                    _join(parent, b, b - rows)
                if y_open and not (z_open and y_was and mark_w[qw - w_row + k] == 0):
                    _join(parent, b, b - n2)
                if top and not z_open:
                    _join(parent, b, slab)
    for j in range(band):  # the seams: the first cell's lower face is the last one's upper
        for k in range(n2):
            if periodic[0] and n0 > 1:
                q = (ghost[0, 0] * shape[0, 1] + j + ghost[0, 1]) * shape[0, 2] + k + ghost[0, 2]
                if mark_u[q] == 0:
                    _join(parent, j * n2 + k, (n0 - 1) * rows + j * n2 + k)
    for i in range(n0):
        for j in range(band):
            if periodic[2] and n2 > 1:
                q = ((i + ghost[2, 0]) * shape[2, 1] + j + ghost[2, 1]) * shape[2, 2] + ghost[2, 2]
                if mark_w[q] == 0:
                    _join(parent, i * rows + j * n2, i * rows + j * n2 + n2 - 1)
        if periodic[1] and n1 > 1:
            for k in range(n2):
                q = ((i + ghost[1, 0]) * shape[1, 1] + ghost[1, 1]) * shape[1, 2] + k + ghost[1, 2]
                if mark_v[q] == 0:
                    _join(parent, i * rows + k, i * rows + (n1 - 1) * n2 + k)
    for b in range(count + 1):  # ascending: parent[b] < b is already a root
        parent[b] = parent[parent[b]]
        size[b] = 0
    for b in range(count):
        size[parent[b]] += 1
    if band < n1:
        size[parent[slab]] += (n1 - band) * n0 * n2
    largest = 0
    for b in range(count + 1):
        if size[b] > size[largest]:
            largest = b
    slab_root = parent[slab]
    flagged = 0
    for i in range(n0):
        for j in range(n1):
            for k in range(n2):
                cell = (i * n1 + j) * n2 + k
                root = parent[i * rows + j * n2 + k] if j < band else slab_root
                flags[cell] = 0 if root == largest else 1
                flagged += flags[cell]
    return flagged


@njit(cache=True)
def _six_forced_faces(cells, periodic, ghost, shape, rows_u, row_range_u, mark_u, mark_v, mark_w,
                      flags):
    """flags[cell] = 1 for the cells all six of whose faces carry an entry, found from the u
    entries (among which every such cell has its lower x face); the number flagged."""
    n0, n1, n2 = cells[0], cells[1], cells[2]
    s1, s2 = shape[0, 1] * shape[0, 2], shape[1, 2]
    found = 0
    for p in range(row_range_u.shape[0]):
        for c in range(row_range_u[p, 0], row_range_u[p, 1]):
            i, j, k0, node = _chord_start(rows_u, c, ghost[0], shape[0])
            if i >= n0:  # the upper wall's faces bound no cell
                continue
            # the chord's first cell's other five faces; along the chord they are consecutive
            high_u = node + (_upper(i, n0, periodic[0]) - i) * s1
            low_v = ((i + ghost[1, 0]) * shape[1, 1] + j + ghost[1, 1]) * s2 + k0 + ghost[1, 2]
            high_v = low_v + (_upper(j, n1, periodic[1]) - j) * s2
            low_w = ((i + ghost[2, 0]) * shape[2, 1] + j + ghost[2, 1]) * shape[2, 2] + k0 + ghost[2, 2]
            first = (i * n1 + j) * n2 + k0
            for t in range(rows_u[c, 3]):
                k = k0 + t
                high_w = low_w + t + _upper(k, n2, periodic[2]) - k
                if (mark_u[high_u + t] & mark_v[low_v + t] & mark_v[high_v + t] & mark_w[low_w + t]
                        & mark_w[high_w]):
                    found += 1 - flags[first + t]  # a SHARED face is listed once per grain
                    flags[first + t] = 1
    return found


@njit(cache=True)
def carry_force(cells, periodic, ghost, shape, rows_u, row_range_u, rows_v, row_range_v,
                rows_w, row_range_w, force_u, force_v, force_w, kept_u, kept_v, kept_w,
                mark_u, mark_v, mark_w, flags, enclosed_fluid, parent, size):
    """What the converged forcing needs after the markers moved, in O(entries): the carried
    force kept at the markers' nodes only, and the cells enclosed by forced faces.

    1. force_c = 0 at the nodes of ``kept_c`` that no entry of the c markers lists (the force
       must be zero off ``kept_c``: only those nodes are visited).
    2. The cells all six of whose faces carry an entry (α_IBM > 0 there: every entry has
       α_p > 0), found from the u entries, among which every such cell has its lower x face;
       with ``enclosed_fluid`` instead every cell outside the largest set of cells connected
       through faces without an entry (``_enclosed_fluid``).

    Returns the u, v, w markers' nodes (flat, entry order: the next call's ``kept``) and the
    enclosed cells as flat indices, ascending, into an array of shape ``cells`` (one scan of
    ``flags``, a byte per cell, puts them in order: cheaper than sorting them).

    cells (3,), periodic (3,)   the grid's cells and periodic axes
    ghost (3, 3), shape (3, 3)  ghost offset and array shape of the u, v, w arrays (row c)
    rows_c, row_range_c         the markers of the u, v, w node sets
    force_c, kept_c             the carried force (flat) and the nodes that may hold it
    mark_c, flags               zeroed int8 flat arrays of the u, v, w arrays' and of
                                ``cells``' sizes, left zeroed
    parent, size                int32 and int64 arrays one longer than ``cells``' size
                                (``enclosed_fluid``: ``_enclosed_fluid``'s work arrays)
    """
    nodes_u = _listed_nodes(rows_u, row_range_u, ghost[0], shape[0], mark_u)
    nodes_v = _listed_nodes(rows_v, row_range_v, ghost[1], shape[1], mark_v)
    nodes_w = _listed_nodes(rows_w, row_range_w, ghost[2], shape[2], mark_w)
    _drop_unmarked(force_u, kept_u, mark_u)
    _drop_unmarked(force_v, kept_v, mark_v)
    _drop_unmarked(force_w, kept_w, mark_w)
    if enclosed_fluid:
        highest = max(_highest_row(rows_u, row_range_u), _highest_row(rows_v, row_range_v),
                      _highest_row(rows_w, row_range_w))
        found = _enclosed_fluid(cells, periodic, ghost, shape, highest, mark_u, mark_v, mark_w,
                                parent=parent, size=size, flags=flags)
    else:
        found = _six_forced_faces(cells, periodic, ghost, shape, rows_u, row_range_u, mark_u,
                                  mark_v, mark_w, flags)
    for nodes, mark in ((nodes_u, mark_u), (nodes_v, mark_v), (nodes_w, mark_w)):
        for q in nodes:
            mark[q] = 0
    enclosed = np.empty(found, np.int64)
    m = 0
    for cell in range(flags.shape[0]):
        if flags[cell]:
            enclosed[m] = cell
            m += 1
            flags[cell] = 0
    return nodes_u, nodes_v, nodes_w, enclosed


@njit(cache=True)
def add_increment(increment, field, force, dt, rows, row_range, ghost, shape):
    """At every entry's node: field += dt · increment, force += increment, increment = 0 (flat
    arrays of one velocity component; the converged forcing's ũ += Δt_k f_inc, f_c += f_inc).
    ``increment`` must be zero off the entries' nodes (``ibm_forcing`` writes only there), and
    is left zero everywhere. A SHARED node, listed once per grain, gets its increment once: the
    later visits add zero. Serial, for that reason.

    rows, row_range, ghost, shape: the component's markers and array (module docstring)
    """
    for p in range(row_range.shape[0]):
        for c in range(row_range[p, 0], row_range[p, 1]):
            node = _chord_start(rows, c, ghost, shape)[3]
            for t in range(rows[c, 3]):
                q = node + t
                f = increment[q]
                field[q] += dt * f
                force[q] += f
                increment[q] = 0.0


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
                        h, viscosity, rows, row_entry, row_range, weight, out):
    """out[p] += Σ α_p σ h³ over the cell-centre entries, σ = −s p I + η (∇u + ∇uᵀ) (dynamic).

    ``pressure_scale`` s converts the stored pressure to a stress (ρ_f for a kinematic pressure).
    The entries are the chords of the cell-centre node set.

    MAC layout: u_c on the faces normal to axis c (``counts[c]``, ``ghosts[c]`` per axis), p at
    the cell centres; the gradients at a centre come from ``_gradient_at_centre``. Serial: it
    runs once per snapshot, and a parallel kernel would cost more compile time than it saves.

    u, v, w     the velocity on the x, y, z faces: 3-D arrays, ghosts included; ``ghosts``
                (3, 3) and ``counts`` (3, 3) the ghost offset and node counts of each
                component's set (row c), ``periodic`` (3,) the periodic axes
    pressure    at the cell centres, 3-D, ghosts included (offset ``pressure_ghost``)
    h, viscosity η;  rows, row_entry, row_range, weight: the cell-centre markers
    out (P, 3, 3)  added into
    """
    cell_volume = h * h * h
    grad = np.empty((3, 3))
    for p in range(row_range.shape[0]):
        for c in range(row_range[p, 0], row_range[p, 1]):
            i, j, k0 = rows[c, 4], rows[c, 5], rows[c, 6]
            for t in range(rows[c, 3]):
                k = k0 + t
                for comp in range(3):
                    field = u if comp == 0 else (v if comp == 1 else w)
                    for a in range(3):
                        grad[comp, a] = _gradient_at_centre(field, ghosts[comp], counts[comp], periodic,
                                                            comp, a, i, j, k, h)
                p_value = pressure_scale * pressure[i + pressure_ghost[0], j + pressure_ghost[1],
                                                    k + pressure_ghost[2]]
                wgt = weight[row_entry[c] + t] * cell_volume
                for a in range(3):
                    for b in range(3):
                        sigma = viscosity * (grad[a, b] + grad[b, a])
                        if a == b:
                            sigma -= p_value
                        out[p, a, b] += wgt * sigma
