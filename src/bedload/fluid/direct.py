"""Direct solvers of ``(s − c Δx²∇²_h) φ = r`` on the MAC grid: fast transforms + tridiagonal in y.

``s = 0, c = 1`` is the pressure Poisson problem of the projection; ``s = 1, c = α_kΔtν/(2Δx²)``
is the Crank–Nicolson (unsteady Stokes) Helmholtz problem of one velocity component. ``∇²_h``
is the 7-point discrete Laplacian with the boundary closure of the unknown's location:

=================  ==============================  =========================  ==============
axis kind          unknowns along the axis         closure                    transform
=================  ==============================  =========================  ==============
``periodic``       n cells or faces                periodic                   FFT (rfft)
``neumann``        n cell centres (pressure)       ghost = interior           DCT-II
``dirichlet_cell`` n cell centres (tangential u)   ghost = −interior (mirror) DST-II
``dirichlet_face`` n − 1 interior faces (normal u) wall value 0               DST-I
=================  ==============================  =========================  ==============

Eigenvalues of the second difference (times Δx²): periodic −4 sin²(πm/n); DCT-II
−4 sin²(πm/2n); DST-II and DST-I −4 sin²(π(m+1)/2n). Inhomogeneous wall values (a moving wall)
are moved to the right-hand side by the caller.

The x and z axes are always transformed. A walled y axis is solved by a batched tridiagonal
sweep (``_kernels.tridiagonal_solve``) on spectra laid out (kx, y, kz) with kz innermost; a
periodic y axis is transformed too and the solve is a division. A walled y may be stretched
(``bedload.grid``): the sweep's rows then carry the y factors of the unknown's location
(``operators.y_rows``), and ``δ²_y`` is the finite-volume second difference of the module
``_kernels``; the x and z transforms and their eigenvalues do not change. The stretched Poisson
operator is not symmetric (its rows are divided by the cell heights), but its singular mode
still has the constant null vector, and a right-hand side is compatible when its
volume-weighted sum vanishes, which the divergence of a velocity with impermeable walls does. Transforms come from
``numpy.fft`` into preallocated buffers (periodic axes, one thread: splitting them over threads
by slabs was measured slower on the quiet 2-core machine, docs/fluid.md) and ``scipy.fft``
(DCT/DST, with ``workers`` threads), chosen by measurement (docs/fluid.md).
No iteration anywhere.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.fft as sfft

from bedload.fluid import _kernels as K

KINDS = ("periodic", "neumann", "dirichlet_cell", "dirichlet_face")
END_CODE = {"neumann": 1.0, "dirichlet_cell": 3.0, "dirichlet_face": 2.0}
_REAL_TRANSFORM = {
    "neumann": (sfft.dct, sfft.idct, 2),
    "dirichlet_cell": (sfft.dst, sfft.idst, 2),
    "dirichlet_face": (sfft.dst, sfft.idst, 1),
}


def eigenvalues(kind: str, cells: int, half_spectrum: bool = False) -> np.ndarray:
    """Eigenvalues (times Δx²) of the 1-D second difference in the order of the transform."""
    if kind == "periodic":
        m = np.arange(cells // 2 + 1 if half_spectrum else cells)
        return -4.0 * np.sin(np.pi * m / cells) ** 2
    if kind == "neumann":
        return -4.0 * np.sin(np.pi * np.arange(cells) / (2 * cells)) ** 2
    if kind == "dirichlet_cell":
        return -4.0 * np.sin(np.pi * (np.arange(cells) + 1) / (2 * cells)) ** 2
    if kind == "dirichlet_face":
        return -4.0 * np.sin(np.pi * (np.arange(cells - 1) + 1) / (2 * cells)) ** 2
    raise ValueError(f"unknown axis kind {kind!r}")


class TridiagonalY:
    """The operator ``s − c(λ0 + λ2) − c δ²_y`` along y with its Thomas factorisations cached
    per (s, c) (a fixed Δt reuses them; an adaptive one refactors, O(modes · ny)).

    ``end_code`` is the closure at both ends (``END_CODE``: 1 Neumann at cell-centred
    unknowns, 3 mirror Dirichlet at cell-centred unknowns, 2 Dirichlet at face unknowns, the
    wall value excluded); ``below``/``above`` (rows,) the y factors of the unknowns' rows
    (``operators.y_rows``; default 1, a uniform y). The end rows' diagonal is that of the
    closure's ghost: ``above + (code − 1) · below`` at the first row (the ghost is the unknown,
    minus it, or absent), likewise at the last.
    """

    def __init__(self, lam0: np.ndarray, lam2: np.ndarray, rows: int, end_code: float, pin: bool,
                 below: np.ndarray | None = None, above: np.ndarray | None = None):
        self.lam0, self.lam2, self.rows = lam0, lam2, rows
        self.end, self.pin = end_code, pin
        self.per_mode = len(lam0) * len(lam2) > 1
        self.below = np.ones(rows) if below is None else np.asarray(below, np.float64)
        self.above = np.ones(rows) if above is None else np.asarray(above, np.float64)
        if self.below.shape != (rows,) or self.above.shape != (rows,):
            raise ValueError(f"y factors of shape {self.below.shape}, {self.above.shape}, expected ({rows},)")
        self.diag = self.below + self.above
        self.diag[0] = self.above[0] + (end_code - 1.0) * self.below[0]
        self.diag[-1] = self.below[-1] + (end_code - 1.0) * self.above[-1]
        if rows == 1:
            self.diag[0] = (end_code - 1.0) * (self.above[0] + self.below[0])
        self._cache: dict[tuple[float, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def factors(self, s: float, c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cp, inv_den, lower): the Thomas factors of the modes, (modes x, rows, modes z), and
        the sub-diagonal −c · below that the forward sweep reads (per row)."""
        key = (s, c)
        if key not in self._cache:
            if len(self._cache) >= 4:
                self._cache.pop(next(iter(self._cache)))
            shape = (len(self.lam0), self.rows, len(self.lam2))
            cp, inv = np.empty(shape), np.empty(shape)
            lower = -c * self.below
            K.tridiagonal_factor(
                lam0=self.lam0, lam2=self.lam2, s=s, c=c, diag=self.diag, lower=lower,
                upper=-c * self.above, pin_singular=self.pin and s == 0.0, cp=cp, inv_den=inv,
            )
            self._cache[key] = (cp, inv, lower)
        return self._cache[key]

    def solve(
        self, r: np.ndarray, x: np.ndarray, s: float, c: float, lo: np.ndarray, hi: np.ndarray,
        b_lo: float = 0.0, b_hi: float = 0.0, force: np.ndarray | None = None, force_coef: float = 0.0,
        clear_force: bool = False,
    ) -> None:
        """x ← solution for right-hand side ``r + force_coef · force`` over the index box
        ``[lo, hi)`` (y = axis 1); ``b_lo``/``b_hi`` are added to the first/last row; ``x`` may
        be ``r``; ``clear_force``: ``force`` is zero over the box afterwards (read first)."""
        cp, inv, lower = self.factors(float(s), float(c))
        if force is None:
            force, force_coef, clear_force = r, 0.0, False
        K.tridiagonal_solve(r=r, force=force, force_coef=float(force_coef), x=x, cp=cp, inv_den=inv,
                            lower=lower, lo=lo, hi=hi, per_mode=self.per_mode, b_lo=float(b_lo),
                            b_hi=float(b_hi), clear_force=bool(clear_force))


class PeriodicSweep:
    """``(1 − c δ²)`` along one periodic axis of n unknowns (a cyclic tridiagonal matrix with
    diagonal 1 + 2c and −c off it and in its corners), solved by Sherman–Morrison: a Thomas
    sweep of the matrix with two modified corners, then a rank-one correction (Press et al.,
    Numerical Recipes, "cyclic"). Its factors depend on c alone, cached per value."""

    def __init__(self, axis: int, n: int):
        if axis not in (0, 2) or n < 3:
            raise ValueError("a periodic sweep runs along axis 0 or 2 over at least 3 unknowns")
        self.axis, self.n = axis, n
        self._cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray, float, float]] = {}

    def factors(self, c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        """(cp, inv_den, z, β/γ, weight) of the kernels ``periodic_sweep_x``/``_z``."""
        if c not in self._cache:
            if len(self._cache) >= 4:
                self._cache.pop(next(iter(self._cache)))
            n, off, diag = self.n, -c, 1.0 + 2.0 * c
            beta = alpha = off
            gamma = -diag
            bb = np.full(n, diag)
            bb[0] -= gamma
            bb[-1] -= alpha * beta / gamma
            cp, inv = np.empty(n), np.empty(n)
            inv[0] = 1.0 / bb[0]
            cp[0] = off * inv[0]
            for i in range(1, n):
                inv[i] = 1.0 / (bb[i] - off * cp[i - 1])
                cp[i] = off * inv[i]
            u = np.zeros(n)
            u[0], u[-1] = gamma, alpha
            z = np.empty(n)
            z[0] = u[0] * inv[0]
            for i in range(1, n):
                z[i] = (u[i] - off * z[i - 1]) * inv[i]
            for i in range(n - 2, -1, -1):
                z[i] -= cp[i] * z[i + 1]
            ratio = beta / gamma
            self._cache[c] = (cp, inv, z, ratio, 1.0 / (1.0 + z[0] + ratio * z[-1]))
        return self._cache[c]

    def solve(self, x: np.ndarray, c: float, lo: np.ndarray, hi: np.ndarray,
              base: np.ndarray | None = None, rhs: np.ndarray | None = None,
              force: np.ndarray | None = None, force_coef: float = 0.0,
              shift: np.ndarray | None = None, clear_force: bool = False) -> None:
        """``x ← (1 − c δ²)⁻¹ x`` in place over the unknowns ``[lo, hi)``; with ``base`` (axis 2
        only) ``x ← base + (1 − c δ²)⁻¹ x``. With ``rhs`` (axis 0 only) the right-hand side is
        ``rhs + force_coef · force + shift`` instead of ``x`` (``force``, ``shift`` optional;
        ``clear_force``: ``force`` is zero over the unknowns afterwards), summed as the sweep
        reads it."""
        cp, inv, z, ratio, weight = self.factors(float(c))
        if self.axis == 0:
            if base is not None:
                raise ValueError("base is added by the axis-2 sweep only")
            r = x if rhs is None else rhs
            K.periodic_sweep_x(r=r, force=r if force is None else force,
                               force_coef=0.0 if force is None else float(force_coef),
                               shift=r if shift is None else shift, shift_coef=0.0 if shift is None else 1.0,
                               x=x, lo=lo, hi=hi, cp=cp, inv_den=inv, off=-float(c), z=z, ratio=ratio,
                               weight=weight, clear_force=bool(clear_force and force is not None))
        else:
            if rhs is not None or force is not None or shift is not None:
                raise ValueError("a right-hand side other than x is read by the axis-0 sweep only")
            K.periodic_sweep_z(x=x, lo=lo, hi=hi, cp=cp, inv_den=inv, off=-float(c), z=z,
                               ratio=ratio, weight=weight, base=x if base is None else base,
                               add_base=base is not None)


class TransformSolver:
    """Solves ``(s − c Δx²∇²_h) φ = r`` for one unknown location (see the module docstring).

    ``cells``: cells per axis; ``kinds``: axis kind per axis; ``y_rows``: the (below, above)
    y factors of the unknowns' rows of a walled, possibly stretched y (``operators.y_rows``;
    None: uniform). ``solve`` takes and returns compact arrays holding only the unknowns (shape
    ``unknown_shape``).
    """

    def __init__(self, cells: Sequence[int], kinds: Sequence[str], workers: int = 1,
                 y_rows: tuple[np.ndarray, np.ndarray] | None = None):
        for k in kinds:
            if k not in KINDS:
                raise ValueError(f"unknown axis kind {k!r}")
        if y_rows is not None and kinds[1] == "periodic":
            raise ValueError("a periodic y axis is transformed: it cannot take stretched y rows")
        self.kinds = tuple(kinds)
        self.workers = int(workers)
        self.unknown_shape = tuple(
            n - 1 if k == "dirichlet_face" else n for n, k in zip(cells, kinds, strict=True)
        )
        self.y_tridiagonal = kinds[1] != "periodic"
        axes = [0, 2] if self.y_tridiagonal else [0, 1, 2]
        self.real_axes = [a for a in axes if kinds[a] != "periodic"]
        self.periodic_axes = [a for a in axes if kinds[a] == "periodic"]
        self.lam = []
        for a in range(3):
            if a not in axes:
                self.lam.append(np.zeros(1))
                continue
            half = bool(self.periodic_axes) and a == self.periodic_axes[-1]
            self.lam.append(eigenvalues(kinds[a], cells[a], half))
        self.spectral_shape = tuple(len(self.lam[a]) if a in axes else self.unknown_shape[a] for a in range(3))
        self.complex = bool(self.periodic_axes)
        # numpy.fft (pocketfft) writing into preallocated buffers: measured faster than
        # scipy.fft, whose fresh output arrays cost page faults (docs/fluid.md).
        self._spectrum = np.empty(self.spectral_shape, np.complex128) if self.complex else None
        self._physical = np.empty(self.unknown_shape) if self.complex else None
        self._y = None
        if self.y_tridiagonal:
            self._y = TridiagonalY(
                self.lam[0], self.lam[2], self.unknown_shape[1], END_CODE[kinds[1]], kinds[1] == "neumann",
                *(y_rows if y_rows is not None else (None, None)),
            )
        self._lo = np.zeros(3, np.int64)
        self._hi = np.array(self.spectral_shape, np.int64)
        self._zero_mode = all(kinds[a] in ("periodic", "neumann") for a in range(3))
        self._lam_sum = None
        if not self.y_tridiagonal:
            self._lam_sum = self.lam[0][:, None, None] + self.lam[1][None, :, None] + self.lam[2][None, None, :]

    def forward(self, r: np.ndarray) -> np.ndarray:
        """Spectrum of ``r`` (into a solver-owned buffer when an axis is periodic)."""
        x = r
        for a in self.real_axes:
            fwd, _, typ = _REAL_TRANSFORM[self.kinds[a]]
            x = fwd(x, type=typ, axis=a, workers=self.workers)
        if self.periodic_axes:
            x = np.fft.rfftn(x, axes=self.periodic_axes, out=self._spectrum)
        return x

    def backward(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Inverse of ``forward`` into ``out`` (default: a solver-owned buffer when an axis is
        periodic, else a new array). With several periodic axes ``x`` is overwritten."""
        if self.periodic_axes:
            sizes = [self.unknown_shape[a] for a in self.periodic_axes]
            physical = out if out is not None and not self.real_axes else self._physical
            # numpy's irfftn step by step (the same calls, so the same bits) with its complex
            # stages in place: irfftn writes them into a new array, measured twice as slow
            for a, n in zip(self.periodic_axes[:-1], sizes[:-1], strict=True):
                x = np.fft.ifft(x, n, a, out=x)
            x = np.fft.irfft(x, sizes[-1], self.periodic_axes[-1], out=physical)
        for a in reversed(self.real_axes):
            _, bwd, typ = _REAL_TRANSFORM[self.kinds[a]]
            x = bwd(x, type=typ, axis=a, workers=self.workers)
        if out is not None and x is not out:
            out[...] = x
            x = out
        return x

    def solve(self, r: np.ndarray, s: float, c: float, out: np.ndarray | None = None) -> np.ndarray:
        """φ with ``(s − c Δx²∇²_h) φ = r``; for a singular problem (s = 0 with only periodic
        and Neumann axes) the compatible solution of zero mean-mode is returned. Written into
        ``out`` if given (any strides, e.g. the interior of a ghosted array), else the result may
        be a solver-owned buffer, valid until the next call."""
        x = np.ascontiguousarray(self.forward(r))  # x and z are always transformed: a new array
        if self.y_tridiagonal:
            self._y.solve(x, x, s, c, self._lo, self._hi)
        else:
            denom = s - c * self._lam_sum
            if s == 0.0 and self._zero_mode:
                denom[0, 0, 0] = 1.0
                x[0, 0, 0] = 0.0
            x /= denom
        return self.backward(x, out)
