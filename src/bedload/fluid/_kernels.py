"""Numba kernels of the staggered finite-volume fluid solver (pure functions on arrays).

Layout (see ``bedload.grid``): every field is ``f[I, J, K]`` = ``[x, y, z]`` with one ghost
layer; the velocity component ``c`` (0 = u, 1 = v, 2 = w) sits on the faces normal to axis
``c`` (face ``I`` is the *lower* face of cell ``I``) and at cell centres along the two other
axes; the pressure sits at cell centres. Loops run over a component's unknowns
``[lo_a, hi_a)`` and never branch on boundaries: ghosts are filled beforehand.

Stencils (one axis shown; ``e_a`` is the unit index step along axis ``a``, ``P`` the point of
``u_c``)::

    advective flux of u_c through the a-faces of its control volume (divergence form, eq. 2)

        F_a(P + e_a/2) = ½[u_a(P + e_a) + u_a(P + e_a − e_c)] · ½[u_c(P) + u_c(P + e_a)]

              u_c(P−e_a)        u_c(P)        u_c(P+e_a)
                  o---------------o---------------o
                          F_a(P−e_a/2)    F_a(P+e_a/2)

        H_c(P) = −Σ_a [F_a(P + e_a/2) − F_a(P − e_a/2)] / Δx_a + ν Σ_{a explicit} δ²_a u_c(P) / Δx²

    7-point second difference      δ²_a f(P) = f(P + e_a) − 2 f(P) + f(P − e_a)
    divergence at cell centre      D(P) = Σ_c [u_c(P + e_c) − u_c(P)] / Δx_c
    gradient at the u_c face       G_c p(P) = [p(P) − p(P − e_c)] / Δx_c

Along y the spacing may vary (``bedload.grid``, ``operators.YFactors``): the kernels take
per-row factors relative to Δx, read once per row outside the innermost k loop (which stays
vectorisable). ``y_flux[c, J]`` = Δx / (control-volume height of row J of component c) scales
the y-flux difference (so Δx_y above is that height), the y term of the divergence (row 0) and
the gradient at a v face (row 1, Δx/g_J); the second difference along y is

    δ²_y f(P) = above[J] f(P + e_y) − centre[J] f(P) + below[J] f(P − e_y)

with ``centre = above + below``: the two one-sided gradients over their spacings, divided by
the control-volume height, times Δx². On a uniform grid every factor is exactly 1 (centre 2),
and each is applied as a product with a term of the uniform expression, so its bits are kept.

Arguments. The kernels with many arrays are called from Python by keyword (``model``,
``stepper``, ``operators``, ``direct``), so two swapped arrays cannot pass silently. ``u, v, w``
are always the full velocity arrays (ghosts included) on the x, y, z faces; ``cells`` (3,) the
cell counts; every other 3-D array is named with its location in the kernel's docstring.

No ``fastmath`` (NaN checks and bit-exact restarts); ``prange`` only over the outer index and
never for reduction variables (``max_abs`` keeps one maximum per slab and combines them
serially), so results do not depend on the thread count.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _explicit_point(uc, u, v, w, i, j, k, ex, ey, ez, q, nu_dx2, ry, ya, yc, yb):  # pragma: no cover - numba
    """H_c at point (i, j, k) of component c = (ex, ey, ez) (its unit index step) and the three
    second differences of u_c there; ``ry``, ``ya``, ``yc``, ``yb``: this row's y factors
    (flux, above, centre, below). Inlined with literal offsets, so LLVM vectorises."""
    f = uc[i, j, k]
    dxx = uc[i + 1, j, k] - 2.0 * f + uc[i - 1, j, k]
    dyy = ya * uc[i, j + 1, k] - yc * f + yb * uc[i, j - 1, k]
    dzz = uc[i, j, k + 1] - 2.0 * f + uc[i, j, k - 1]
    flux = (u[i + 1, j, k] + u[i + 1 - ex, j - ey, k - ez]) * (f + uc[i + 1, j, k])
    flux -= (u[i, j, k] + u[i - ex, j - ey, k - ez]) * (uc[i - 1, j, k] + f)
    flux += (v[i, j + 1, k] + v[i - ex, j + 1 - ey, k - ez]) * (f + uc[i, j + 1, k]) * ry
    flux -= (v[i, j, k] + v[i - ex, j - ey, k - ez]) * (uc[i, j - 1, k] + f) * ry
    flux += (w[i, j, k + 1] + w[i - ex, j - ey, k + 1 - ez]) * (f + uc[i, j, k + 1])
    flux -= (w[i, j, k] + w[i - ex, j - ey, k - ez]) * (uc[i, j, k - 1] + f)
    h = -q * flux + nu_dx2[0] * dxx + nu_dx2[1] * dyy + nu_dx2[2] * dzz
    return f, h, dxx, dyy, dzz


@njit(cache=True, parallel=True)
def explicit_terms(u, v, w, h_old, p, cells, q, nu_dx2, dt_gamma, dt_zeta, adt_dx, adt_force, cn, h, out,
                   pred, with_pred, y_flux, y_above, y_centre, y_below):  # pragma: no cover
    """Advection, explicit viscous terms and the right-hand side of substep k, all three
    components in one pass over the cells (``h_old``, ``h``, ``out``, ``pred``: tuples of 3
    arrays)::

        h_c    = H_c = −Σ_a ΔF_a / Δx_a + Σ_a nu_dx2[a] δ²_a u_c
        out_c  = u_c + Δt γ_k h_c + Δt ζ_k h_old_c − α_kΔt G_c p + adt_force[c] + Σ_a cn[a] δ²_a u_c
        pred_c = out_c + Σ_a cn[a] δ²_a u_c        (the explicit predictor; only if ``with_pred``)

    ``q = 1/(4Δx)`` (the two ½ of each interpolated flux); ``nu_dx2[a] = ν/Δx²`` on explicit
    axes, 0 on implicit ones; ``cn[a] = α_kΔtν/(2Δx²)`` on implicit axes, 0 elsewhere;
    ``adt_dx = α_kΔt/Δx``; ``adt_force[c] = α_kΔt f_c`` (uniform body force); ``y_flux``,
    ``y_above``, ``y_centre``, ``y_below`` (3, ny + 2): the y factors (module docstring).
    ``y_flux = None`` (a uniform y; the other three are then not read) compiles a
    specialisation with literal factors that LLVM folds away: with the factors' twelve extra
    multiplications per cell this kernel was measurably slower on the reference box (the
    commit that added the specialisation gives the timings).
    Runs over every cell index 1..n per axis; at a wall this includes the wall face of the
    normal component, whose value is meaningless and reset to 0 by the ghost filling.

    u, v, w      the velocity u^{k−1} on the x, y, z faces, ghosts filled
    p            the pressure p^{k−1} at the cell centres, ghosts filled
    h_old, h     (u, v, w)-face arrays: H of the previous substep (read), of this one (written)
    out, pred    (u, v, w)-face arrays written over the cells: the right-hand side, the predictor
    cells (3,); q, nu_dx2 (3,), dt_gamma = Δtγ_k, dt_zeta = Δtζ_k, adt_dx, adt_force (3,), cn (3,)
    with_pred    also write ``pred``
    """
    hu, hv, hw = h
    ou, ov, ow = out
    pu, pv, pw = pred
    gu, gv, gw = h_old
    c0, c1, c2 = cn[0], cn[1], cn[2]
    for i in prange(1, cells[0] + 1):
        for j in range(1, cells[1] + 1):
            if y_flux is None:  # uniform y: literal factors, which LLVM folds away (x · 1.0 is x)
                ru = au = bu = rv = av = bv = rw = aw = bw = 1.0
                mu = mv = mw = 2.0
            else:
                ru, au, mu, bu = y_flux[0, j], y_above[0, j], y_centre[0, j], y_below[0, j]
                rv, av, mv, bv = y_flux[1, j], y_above[1, j], y_centre[1, j], y_below[1, j]
                rw, aw, mw, bw = y_flux[2, j], y_above[2, j], y_centre[2, j], y_below[2, j]
            adt_dy = adt_dx * rv  # α_kΔt/g_J: the v face's gradient over its centres' distance
            for k in range(1, cells[2] + 1):
                pc = p[i, j, k]
                f, hc, a, b, c = _explicit_point(u, u, v, w, i, j, k, 1, 0, 0, q, nu_dx2, ru, au, mu, bu)
                hu[i, j, k] = hc
                ou[i, j, k] = (f + dt_gamma * hc + dt_zeta * gu[i, j, k] - adt_dx * (pc - p[i - 1, j, k])
                               + adt_force[0] + c0 * a + c1 * b + c2 * c)
                f, hc, a, b, c = _explicit_point(v, u, v, w, i, j, k, 0, 1, 0, q, nu_dx2, rv, av, mv, bv)
                hv[i, j, k] = hc
                ov[i, j, k] = (f + dt_gamma * hc + dt_zeta * gv[i, j, k] - adt_dy * (pc - p[i, j - 1, k])
                               + adt_force[1] + c0 * a + c1 * b + c2 * c)
                f, hc, a, b, c = _explicit_point(w, u, v, w, i, j, k, 0, 0, 1, q, nu_dx2, rw, aw, mw, bw)
                hw[i, j, k] = hc
                ow[i, j, k] = (f + dt_gamma * hc + dt_zeta * gw[i, j, k] - adt_dx * (pc - p[i, j, k - 1])
                               + adt_force[2] + c0 * a + c1 * b + c2 * c)
            if with_pred:  # a second pass over the row, still in cache (one pass would not vectorise)
                for k in range(1, cells[2] + 1):
                    pu[i, j, k] = ou[i, j, k] + _cn_terms(u, i, j, k, c0, c1, c2, au, mu, bu)
                    pv[i, j, k] = ov[i, j, k] + _cn_terms(v, i, j, k, c0, c1, c2, av, mv, bv)
                    pw[i, j, k] = ow[i, j, k] + _cn_terms(w, i, j, k, c0, c1, c2, aw, mw, bw)


@njit(cache=True, inline="always")
def _cn_terms(uc, i, j, k, c0, c1, c2, ya, yc, yb):  # pragma: no cover - numba
    """Σ_a cn[a] δ²_a uc at (i, j, k), summed as in ``explicit_terms`` (``ya``, ``yc``, ``yb``:
    the row's y factors above, centre, below)."""
    f = uc[i, j, k]
    return (c0 * (uc[i + 1, j, k] - 2.0 * f + uc[i - 1, j, k])
            + c1 * (ya * uc[i, j + 1, k] - yc * f + yb * uc[i, j - 1, k])
            + c2 * (uc[i, j, k + 1] - 2.0 * f + uc[i, j, k - 1]))


@njit(cache=True, inline="always")
def _subtract_gradient_at(u, v, w, phi, i, j, k, coef, coef_v):  # pragma: no cover - numba
    """u_c(P) −= coef · [φ(P) − φ(P − e_c)] for the three components at cell index P (``coef_v``
    for v: this row's coef · Δx/g_J); φ(P)."""
    f = phi[i, j, k]
    u[i, j, k] -= coef * (f - phi[i - 1, j, k])
    v[i, j, k] -= coef_v * (f - phi[i, j - 1, k])
    w[i, j, k] -= coef * (f - phi[i, j, k - 1])
    return f


@njit(cache=True, parallel=True)
def project_velocity(u, v, w, p, phi, cells, coef, y_grad, modes, lower, upper):  # pragma: no cover - numba
    """u_c −= coef · [φ(P) − φ(P − e_c)] for the three components and p += φ, over every cell
    index 1..n (``coef = α_kΔt/Δx``; for v times ``y_grad[J]`` = Δx/g_J, the v rows of
    ``YFactors.flux``), with the ghost layers of φ filled first and those of the
    four results after, as ``fill_ghost_layers`` fills them axis after axis (``modes``,
    ``lower``, ``upper``: (4, 3) arrays, row u, v, w, p (φ takes p's), column the axis;
    ``operators.ghost_rules``). At a wall face φ's zero-gradient ghost makes the correction
    vanish, so the wall stays impermeable.

    The ghosts of x-slab i are filled inside its iteration (``_fill_slab``: φ's before its
    cells, which read them, the results' after), while the slab is in cache (separate passes
    read the strided z layers from memory); an iteration reads only the interior of the slab
    below, never its ghosts, so the slabs do not race. The x layers need other slabs: φ's
    before the loop, the results' after it (``_fill_x_layers``). Each ghost gets the same
    expression of the same values as with the separate passes (x, then y, then z): the same
    bits.

    u, v, w: the velocity on the x, y, z faces; p, phi: at the cell centres (3-D, ghosts
    included, all updated in place); cells (3,); coef = α_kΔt/Δx; y_grad (ny + 2,).
    """
    _fill_x_layers(phi, cells, modes[3], lower[3], upper[3])
    for i in prange(1, cells[0] + 1):
        _fill_slab(phi, i, cells, modes[3], lower[3], upper[3])
        for j in range(1, cells[1] + 1):
            coef_v = coef * y_grad[j]
            for k in range(1, cells[2] + 1):
                p[i, j, k] += _subtract_gradient_at(u, v, w, phi, i, j, k, coef, coef_v)
        _fill_slab(u, i, cells, modes[0], lower[0], upper[0])
        _fill_slab(v, i, cells, modes[1], lower[1], upper[1])
        _fill_slab(w, i, cells, modes[2], lower[2], upper[2])
        _fill_slab(p, i, cells, modes[3], lower[3], upper[3])
    _fill_x_layers(u, cells, modes[0], lower[0], upper[0])
    _fill_x_layers(v, cells, modes[1], lower[1], upper[1])
    _fill_x_layers(w, cells, modes[2], lower[2], upper[2])
    _fill_x_layers(p, cells, modes[3], lower[3], upper[3])


@njit(cache=True, parallel=True)
def subtract_gradient(u, v, w, phi, cells, coef, y_grad):  # pragma: no cover - numba
    """``project_velocity``'s correction without the pressure update and the ghosts (a
    right-hand side's pressure term): u, v, w on the x, y, z faces (or the right-hand side
    there) lose coef · G φ over the cells (``y_grad`` as there); ``phi`` at the cell centres,
    ghosts filled."""
    for i in prange(1, cells[0] + 1):
        for j in range(1, cells[1] + 1):
            coef_v = coef * y_grad[j]
            for k in range(1, cells[2] + 1):
                _subtract_gradient_at(u, v, w, phi, i, j, k, coef, coef_v)


@njit(cache=True, parallel=True)
def add_laplacian(r, uc, lo, hi, coef, out, y_above, y_centre, y_below):  # pragma: no cover - numba
    """``out = r + Σ_a coef[a] δ²_a uc`` over the unknowns (the explicit predictor: the
    right-hand side plus the explicit half of Crank–Nicolson once more). ``out`` may be ``r``.

    r, uc, out: one velocity component's arrays (its faces, ghosts included; ``uc`` with ghosts
    filled); lo, hi (3,): its unknowns ``[lo, hi)`` (``Grid.interior``); coef (3,) per axis;
    y_above, y_centre, y_below (ny + 2,): the component's rows of the y factors.
    """
    c0, c1, c2 = coef[0], coef[1], coef[2]
    for i in prange(lo[0], hi[0]):
        for j in range(lo[1], hi[1]):
            ya, yc, yb = y_above[j], y_centre[j], y_below[j]
            for k in range(lo[2], hi[2]):
                out[i, j, k] = r[i, j, k] + _cn_terms(uc, i, j, k, c0, c1, c2, ya, yc, yb)


@njit(cache=True, inline="always")
def _divergence_at(u, v, w, i, j, k, i_up, j_up, k_up, ry):  # pragma: no cover - numba
    """D(i, j, k) · Δx with the upper faces read at i_up, j_up, k_up; ``ry`` = Δx/h_J scales
    each v term on its own, so that ry = 1 keeps the bits of the uniform sum."""
    return u[i_up, j, k] - u[i, j, k] + ry * v[i, j_up, k] - ry * v[i, j, k] + w[i, j, k_up] - w[i, j, k]


@njit(cache=True, parallel=True)
def divergence(u, v, w, scale, out, top, y_flux):  # pragma: no cover - numba
    """``out[I-1, J-1, K-1] = scale · D(I, J, K)`` for every cell (``out`` has the cell shape).

    The upper face of the last cell along axis a is read at index ``top[a]``: 1 on a periodic
    axis (the value its ghost copy would hold, so that ghost need not be filled), n + 1 (the
    wall face, which must be 0) on a walled one. No other ghost is read; the last z cell is
    its own statement so that the k loop stays branch-free.

    u, v, w: on the x, y, z faces (ghosts included; the wall faces filled); ``out``: at the cell
    centres, compact (no ghosts); ``top`` (3,) int; ``y_flux`` (ny + 2,): Δx/h_J (the cell rows
    of ``YFactors.flux``).
    """
    nx, ny, nz = out.shape
    for i in prange(1, nx + 1):
        i_up = i + 1 if i < nx else top[0]
        for j in range(1, ny + 1):
            j_up = j + 1 if j < ny else top[1]
            ry = y_flux[j]
            for k in range(1, nz):
                out[i - 1, j - 1, k - 1] = scale * _divergence_at(u, v, w, i, j, k, i_up, j_up, k + 1, ry)
            out[i - 1, j - 1, nz - 1] = scale * _divergence_at(u, v, w, i, j, nz, i_up, j_up, top[2], ry)


@njit(cache=True, parallel=True)
def tridiagonal_factor(lam0, lam2, s, c, diag, lower, upper, pin_singular, cp, inv_den):  # pragma: no cover
    """Thomas factorisation of ``(s − c(λ0[i] + λ2[k]) − c δ²_y)`` for every mode (i, k).

    Rows j = 0 .. n_rows−1 along y; ``−δ²_y`` has ``diag[j]`` on its diagonal, the matrix's
    off-diagonals are ``lower[j]`` (column j − 1) and ``upper[j]`` (column j + 1), already
    times −c (``direct.TridiagonalY``: the y factors and the end rows' closures). With
    ``pin_singular`` a singular mode (s = 0, λ = 0, Neumann both ends) gets x = 0 on its first
    row, which fixes the free constant of a compatible system (any one row may go: the other
    rows imply it, the weights of the row sums being the cell heights).
    Fills ``cp`` (modified super-diagonal) and ``inv_den`` (1/pivot), shape (n0, n_rows, n2).

    lam0 (n0,), lam2 (n2,): the eigenvalues of the transformed x and z axes (one zero each in
    physical space); s, c the operator's coefficients; diag, lower, upper (n_rows,).
    """
    n_rows = diag.shape[0]
    for i in prange(lam0.shape[0]):
        for k in range(lam2.shape[0]):
            base = s - c * (lam0[i] + lam2[k])
            if pin_singular and base == 0.0:
                cp[i, 0, k] = 0.0
                inv_den[i, 0, k] = 0.0
            else:
                den = base + c * diag[0]
                cp[i, 0, k] = upper[0] / den
                inv_den[i, 0, k] = 1.0 / den
            for j in range(1, n_rows):
                den = base + c * diag[j] - lower[j] * cp[i, j - 1, k]
                cp[i, j, k] = upper[j] / den
                inv_den[i, j, k] = 1.0 / den


@njit(cache=True, parallel=True)
def tridiagonal_solve(r, force, force_coef, x, cp, inv_den, lower, lo, hi, per_mode, b_lo, b_hi,
                      clear_force):  # pragma: no cover
    """Solve along axis 1 over ``[lo, hi)`` with a ``tridiagonal_factor`` factorisation.

    The right-hand side is ``r + force_coef · force`` (the IBM force of a forcing subloop, read
    in the forward sweep instead of a summed copy; pass ``force = r`` and 0 without one), ``x``
    the solution (may be ``r``); with ``clear_force`` (only for a ``force`` distinct from ``r``
    and ``x``) each force value is set to 0 once read, instead of a separate pass that zeroes
    it for the next substep; ``b_lo``/``b_hi``
    are added to the first/last row of every column (a moving wall's known mirror value).
    ``per_mode``: the factorisation has one entry per (i, k) (spectral space); otherwise a single
    one (i = k = 0) serves every column (physical space, where the operator does not vary).
    Forward sweep ``x_j = (r_j − lower_j·x_{j−1})/pivot_j``, back substitution
    ``x_j −= cp_j x_{j+1}``; k is innermost, so both sweeps vectorise over the modes. In
    physical space each row's pivot and ``cp`` are read once per row, outside the k loop
    (with an index that varies with k the loop does not vectorise).

    r, force, x: 3-D arrays of one component's layout (its faces, ghosts included, in physical
    space; the compact spectra in spectral space), solved over the box lo, hi (3,); cp, inv_den
    from ``tridiagonal_factor``, lower (rows,) the sub-diagonal it was given.
    """
    j0, j1 = lo[1], hi[1]
    for i in prange(lo[0], hi[0]):
        fi = i - lo[0] if per_mode else 0
        for j in range(j0, j1):
            extra = b_hi if j == j1 - 1 else 0.0
            off = lower[j - j0]
            if per_mode:
                _forward_row_modes(r, force, force_coef, x, inv_den, off, i, j, j0, lo[2], hi[2], fi,
                                   b_lo, extra)
            else:
                _forward_row(r, force, force_coef, x, inv_den[0, j - j0, 0], off, i, j, j0, lo[2], hi[2],
                             b_lo, extra)
            if clear_force:
                for k in range(lo[2], hi[2]):
                    force[i, j, k] = 0.0
        for j in range(j1 - 2, j0 - 1, -1):
            if per_mode:
                for k in range(lo[2], hi[2]):
                    x[i, j, k] -= cp[fi, j - j0, k - lo[2]] * x[i, j + 1, k]
            else:
                c = cp[0, j - j0, 0]
                for k in range(lo[2], hi[2]):
                    x[i, j, k] -= c * x[i, j + 1, k]


@njit(cache=True, inline="always")
def _forward_row(r, force, force_coef, x, pivot, off, i, j, j0, k0, k1, b_lo, extra):  # pragma: no cover
    """Forward sweep of row j of column slab i with one pivot for every column (``b_lo`` added
    on the first row, ``extra`` on this one; ``off``: the row's sub-diagonal)."""
    if j == j0:
        for k in range(k0, k1):
            x[i, j, k] = (r[i, j, k] + force_coef * force[i, j, k] + b_lo + extra) * pivot
    else:
        for k in range(k0, k1):
            x[i, j, k] = (r[i, j, k] + force_coef * force[i, j, k] + extra - off * x[i, j - 1, k]) * pivot


@njit(cache=True, inline="always")
def _forward_row_modes(r, force, force_coef, x, inv_den, off, i, j, j0, k0, k1, fi, b_lo,
                       extra):  # pragma: no cover
    """Forward sweep of row j of slab i with one pivot per mode (i, k) (``b_lo``, ``extra`` as
    in ``_forward_row``)."""
    for k in range(k0, k1):
        rhs = r[i, j, k] + force_coef * force[i, j, k]
        if j == j0:
            rhs = rhs + b_lo + extra
        else:
            rhs = rhs + extra - off * x[i, j - 1, k]
        x[i, j, k] = rhs * inv_den[fi, j - j0, k - k0]


@njit(cache=True, parallel=True)
def max_abs(f, lo, hi):  # pragma: no cover - numba
    """``max |f|`` over ``[lo, hi)``, NaN if any value is NaN: the maximum of each x-slab in
    parallel, then theirs (a maximum does not depend on the order: the same for any thread count)."""
    slabs = np.zeros(hi[0] - lo[0])
    for s in prange(hi[0] - lo[0]):
        m = 0.0
        nan = False
        for j in range(lo[1], hi[1]):
            for k in range(lo[2], hi[2]):
                a = abs(f[lo[0] + s, j, k])
                nan |= a != a
                m = max(m, a)
        slabs[s] = math.nan if nan else m
    m = 0.0
    for s in range(slabs.shape[0]):
        if slabs[s] != slabs[s]:
            return slabs[s]
        m = max(m, slabs[s])
    return m


@njit(cache=True, inline="always")
def _fill_ends(f, k, n, mode, lower, upper):  # pragma: no cover - numba
    """Ghosts f[0, k] and f[n+1, k] along the first axis of the 2-D ``f`` (a plane of a field
    through that axis; the rule of ``fill_ghost_layers``)."""
    if mode == 0:
        f[0, k] = f[n, k]
        f[n + 1, k] = f[1, k]
    elif mode == 1:
        f[1, k] = 0.0
        f[n + 1, k] = 0.0
        f[0, k] = -f[2, k]
    elif mode == 2:
        f[0, k] = 2.0 * lower - f[1, k]
        f[n + 1, k] = 2.0 * upper - f[n, k]
    else:
        f[0, k] = f[1, k]
        f[n + 1, k] = f[n, k]


@njit(cache=True)
def fill_ghost_layers(f, n, mode, lower, upper):  # pragma: no cover - numba
    """Ghost layers 0 and n+1 along the *first* axis of ``f`` (pass a transposed view for
    the others). ``mode`` 0: periodic copy; 1: normal component at walls (wall faces 1 and
    n+1 set to 0, odd reflection beyond); 2: mirror of a tangential/cell-centred value
    ``2 U_wall − f_interior`` with U_wall = ``lower`` / ``upper``; 3: zero normal gradient."""
    for j in range(f.shape[1]):
        plane = f[:, j]
        for k in range(f.shape[2]):
            _fill_ends(plane, k, n, mode, lower, upper)


@njit(cache=True)
def _fill_slab(f, i, cells, mode, lower, upper):  # pragma: no cover - numba
    """Ghosts of x-slab i of ``f`` (``mode``, ``lower``, ``upper`` per axis): the y layers over
    the interior z, then the z layers over every y — the order of the separate passes, whose
    y pass also covers the z ghosts that the z pass then overwrites. (Slices and ``.T``, not
    ``transpose(axes)``: that one costs seconds of compile time.)"""
    ny, nz = cells[1], cells[2]
    slab = f[i]
    for k in range(1, nz + 1):
        _fill_ends(slab, k, ny, mode[1], lower[1], upper[1])
    along_z = slab.T
    for j in range(ny + 2):
        _fill_ends(along_z, j, nz, mode[2], lower[2], upper[2])


@njit(cache=True)
def _fill_x_layers(f, cells, mode, lower, upper):  # pragma: no cover - numba
    """The x ghost layers of a field whose slabs 1..n have their y and z ghosts (``_fill_slab``):
    x over the interior (y, z), then the y and z ghosts of the slabs it set (0, n+1, and the
    wall face 1 of a normal component)."""
    nx, ny, nz = cells[0], cells[1], cells[2]
    for j in range(1, ny + 1):
        plane = f[:, j]
        for k in range(1, nz + 1):
            _fill_ends(plane, k, nx, mode[0], lower[0], upper[0])
    _fill_slab(f, 0, cells, mode, lower, upper)
    _fill_slab(f, nx + 1, cells, mode, lower, upper)
    if mode[0] == 1:
        _fill_slab(f, 1, cells, mode, lower, upper)


@njit(cache=True, parallel=True)
def cn_base_terms(base, lo, hi, coef, out, y_above, y_centre, y_below):  # pragma: no cover
    """``out = coef Σ_a δ²_a base − base`` over the unknowns: the part of the residual of the
    Crank–Nicolson system ``(1 − coef δ²) u* = r`` at ``u* = base`` that does not depend on the
    right-hand side (all three axes implicit; the moving walls' mirror values come with the
    ghosts of ``base``). The factorised scheme's delta form solves for δu from
    ``r + out``; ``base`` = u^{k−1} is fixed over a substep, so every forcing subloop of the
    substep reuses ``out`` and only the 7-point stencil's first evaluation is paid.

    base, out: one velocity component's arrays (its faces, ghosts included; ``base`` with ghosts
    filled); lo, hi (3,): its unknowns ``[lo, hi)``; y_above, y_centre, y_below (ny + 2,): the
    component's rows of the y factors (the diagonal is 4 + centre: 6 on a uniform grid).
    """
    for i in prange(lo[0], hi[0]):
        for j in range(lo[1], hi[1]):
            ya, yb, diag = y_above[j], y_below[j], 4.0 + y_centre[j]
            for k in range(lo[2], hi[2]):
                f = base[i, j, k]
                lap = (base[i + 1, j, k] + base[i - 1, j, k] + ya * base[i, j + 1, k] + yb * base[i, j - 1, k]
                       + base[i, j, k + 1] + base[i, j, k - 1] - diag * f)
                out[i, j, k] = coef * lap - f


@njit(cache=True, parallel=True)
def periodic_sweep_x(r, force, force_coef, shift, shift_coef, x, lo, hi, cp, inv_den, off, z, ratio,
                     weight, clear_force):  # pragma: no cover
    """Along axis 0 over ``[lo, hi)``: ``x ← (1 − c δ²_x)⁻¹ (r + force_coef · force + shift_coef ·
    shift)`` on a periodic axis, by Sherman–Morrison on a tridiagonal system (Press et al.,
    Numerical Recipes, "cyclic"). The right-hand side is summed as the forward sweep reads it
    (the factorised scheme's residual, ``cn_base_terms``, without a pass of its own); ``x`` may
    be ``r`` (pass ``force = shift = r`` and zero coefficients for an in-place solve); with
    ``clear_force`` (a ``force`` distinct from ``r`` and ``x``) each force value is set to 0
    once read.

    r, force, shift, x: one component's arrays (ghosts included); cp, inv_den (n,): the Thomas
    factors of the modified tridiagonal matrix; off = −c; z (n,): its solution for the
    correction vector; ratio, weight: β/γ and 1/(1 + z₀ + z_{n−1}β/γ) (``direct.PeriodicSweep``).
    Axis 2 innermost, so every sweep vectorises over k.
    """
    n, i0, k0, k1 = hi[0] - lo[0], lo[0], lo[2], hi[2]
    for j in prange(lo[1], hi[1]):
        p = inv_den[0]
        for k in range(k0, k1):
            x[i0, j, k] = (r[i0, j, k] + force_coef * force[i0, j, k] + shift_coef * shift[i0, j, k]) * p
        for i in range(1, n):
            p = inv_den[i]
            for k in range(k0, k1):
                x[i0 + i, j, k] = (r[i0 + i, j, k] + force_coef * force[i0 + i, j, k]
                                   + shift_coef * shift[i0 + i, j, k] - off * x[i0 + i - 1, j, k]) * p
        if clear_force:
            for i in range(n):
                for k in range(k0, k1):
                    force[i0 + i, j, k] = 0.0
        for i in range(n - 2, -1, -1):
            q = cp[i]
            for k in range(k0, k1):
                x[i0 + i, j, k] -= q * x[i0 + i + 1, j, k]
        f = np.empty(k1 - k0)
        for k in range(k0, k1):
            f[k - k0] = (x[i0, j, k] + ratio * x[i0 + n - 1, j, k]) * weight
        for i in range(n):
            zi = z[i]
            for k in range(k0, k1):
                x[i0 + i, j, k] -= f[k - k0] * zi


@njit(cache=True, inline="always")
def _periodic_z_slab(x, i, j0, j1, k0, n, cp, inv_den, off, z, ratio, weight, base, add_base):  # pragma: no cover
    """The cyclic sweep along axis 2 of x-slab i (``periodic_sweep_z``). The recurrence runs
    along k with j innermost: the lines of the slab advance together, so consecutive operations
    are independent instead of each waiting for the last."""
    p = inv_den[0]
    for j in range(j0, j1):
        x[i, j, k0] *= p
    for k in range(1, n):
        p = inv_den[k]
        for j in range(j0, j1):
            x[i, j, k0 + k] = (x[i, j, k0 + k] - off * x[i, j, k0 + k - 1]) * p
    for k in range(n - 2, -1, -1):
        q = cp[k]
        for j in range(j0, j1):
            x[i, j, k0 + k] -= q * x[i, j, k0 + k + 1]
    f = np.empty(j1 - j0)
    for j in range(j0, j1):
        f[j - j0] = (x[i, j, k0] + ratio * x[i, j, k0 + n - 1]) * weight
    for j in range(j0, j1):
        fj = f[j - j0]
        if add_base:
            for k in range(n):
                x[i, j, k0 + k] = base[i, j, k0 + k] + x[i, j, k0 + k] - fj * z[k]
        else:
            for k in range(n):
                x[i, j, k0 + k] -= fj * z[k]


@njit(cache=True, parallel=True)
def periodic_sweep_z(x, lo, hi, cp, inv_den, off, z, ratio, weight, base, add_base):  # pragma: no cover
    """``periodic_sweep_x`` along axis 2, in place; with ``add_base`` the result is ``base + x``
    (the last sweep of the delta form returns u* = base + δu in the same pass)."""
    for i in prange(lo[0], hi[0]):
        _periodic_z_slab(x, i, lo[1], hi[1], lo[2], hi[2] - lo[2], cp, inv_den, off, z, ratio, weight,
                         base, add_base)


@njit(cache=True, parallel=True)
def factored_yz_sweeps(x, base, lo, hi, cp_y, inv_y, lower_y, cp_z, inv_z, off_z, z, ratio,
                       weight):  # pragma: no cover
    """``x ← base + (1 − c δ²_z)⁻¹ (1 − c δ²_y)⁻¹ x`` over ``[lo, hi)``: the factorised scheme's
    y sweep (a Thomas sweep with the walls' closures in its factors, zero wall values: the delta
    form) and its periodic z sweep (``periodic_sweep_z`` with ``add_base``), one x-slab after
    the other, so that the slab stays in cache for the five passes over it instead of the
    array going through memory five times.

    x, base: one velocity component's arrays (ghosts included); lo, hi (3,): its unknowns;
    cp_y, inv_y, lower_y (rows,): the physical-space Thomas factors along y and its sub-diagonal
    (``TridiagonalY.factors``); off_z = −c; cp_z, inv_z, z (n,), ratio, weight: the cyclic
    factors along z (``direct.PeriodicSweep``).
    """
    j0, j1, k0, k1 = lo[1], hi[1], lo[2], hi[2]
    for i in prange(lo[0], hi[0]):
        p = inv_y[0]
        for k in range(k0, k1):
            x[i, j0, k] *= p
        for j in range(j0 + 1, j1):
            p, off_y = inv_y[j - j0], lower_y[j - j0]
            for k in range(k0, k1):
                x[i, j, k] = (x[i, j, k] - off_y * x[i, j - 1, k]) * p
        for j in range(j1 - 2, j0 - 1, -1):
            q = cp_y[j - j0]
            for k in range(k0, k1):
                x[i, j, k] -= q * x[i, j + 1, k]
        _periodic_z_slab(x, i, j0, j1, k0, k1 - k0, cp_z, inv_z, off_z, z, ratio, weight, base, True)
