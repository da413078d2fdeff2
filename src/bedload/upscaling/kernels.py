"""The weighting function of eq. (11) and its integrals over points, spheres and planes.

The kernel is Gaussian in y and uniform over the periodic x-z plane:

    G(y, y') = exp(-((y - y')/h_g)^2) / (L_x L_z N(y)),
    N(y) = ∫_0^{L_y} exp(-((y - y'')/h_g)^2) dy''
             = h_g √π / 2 [erf(y/h_g) + erf((L_y - y)/h_g)].

Its standard deviation is h_g/√2 (not h_g). The normalisation N(y) is per output height y, so
∫_V G(y, y') dv' = 1 at every y; near the walls the truncated kernel is asymmetric and the
averages there are biased (the balances are not expected to close within ~2 h_g of a wall).

Three ways the kernel meets the data:

* ``point_weights``: G at particle centres (eqs. 14, 17, 20, 23, 24);
* ``sphere_weights``: G integrated over each sphere's volume inside [0, L_y] (eq. 13 with a
  sharp indicator α), in closed form with erf: the volume fraction φ;
* ``segment_weights``: G integrated along contact branches (the optional exact contact stress);
* ``plane_weights``: G applied to x-z plane means stored at cell-centre heights y_j (eqs. 12,
  16), each taken as its cell's mean and G integrated exactly over the cell.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erf


def normalisation(y: np.ndarray, hg: float, ly: float) -> np.ndarray:
    """N(y) = ∫_0^{L_y} exp(-((y - y'')/h_g)^2) dy'' (the denominator of eq. 11)."""
    return 0.5 * hg * math.sqrt(math.pi) * (erf(y / hg) + erf((ly - y) / hg))


def point_weights(y: np.ndarray, yp: np.ndarray, hg: float, ly: float, area: float) -> np.ndarray:
    """G(y_i, y_p) of eq. (11), shape (len(y), len(yp)), in 1/volume."""
    w = np.exp(-(((y[:, None] - yp[None, :]) / hg) ** 2))
    return w / (area * normalisation(y, hg, ly))[:, None]


def sphere_weights(
    y: np.ndarray, yp: np.ndarray, radius: np.ndarray, hg: float, ly: float, area: float
) -> np.ndarray:
    """∫_{V_p ∩ [0, L_y]} G(y_i, y') dv' for spheres at heights yp, shape (len(y), len(yp)).

    The sphere's cross-section at y' = y_p + s is π(R² − s²); with a = y − y_p and t = s − a,

        ∫_{s1}^{s2} π(R² − s²) e^{−((a − s)/h)²} ds = π [(R² − a²) ΔE0 − 2a ΔE1 − ΔE2],
        E0 = h√π/2 erf(t/h),  E1 = −h²/2 e^{−t²/h²},  E2 = h²/2 (E0 − t e^{−t²/h²}),

    with s1 = max(−R, −y_p), s2 = min(R, L_y − y_p): the parts of a sphere outside the domain
    (the lower halves of the fixed grains of the rough wall) do not count.
    """
    a = y[:, None] - yp[None, :]
    r = radius[None, :]
    s1 = np.maximum(-r, -yp[None, :])
    s2 = np.minimum(r, ly - yp[None, :])
    s2 = np.maximum(s2, s1)
    t1, t2 = s1 - a, s2 - a
    sq = 0.5 * hg * math.sqrt(math.pi)

    def antiderivatives(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        e = np.exp(-((t / hg) ** 2))
        e0 = sq * erf(t / hg)
        return e0, -0.5 * hg * hg * e, 0.5 * hg * hg * (e0 - t * e)

    a0, a1, a2 = antiderivatives(t1)
    b0, b1, b2 = antiderivatives(t2)
    integral = math.pi * ((r * r - a * a) * (b0 - a0) - 2.0 * a * (b1 - a1) - (b2 - a2))
    return integral / (area * normalisation(y, hg, ly))[:, None]


def segment_weights(y: np.ndarray, y_start: np.ndarray, rise: np.ndarray, hg: float, ly: float,
                    area: float) -> np.ndarray:
    """∫_0^1 G(y_i, y_s + s Δ) ds for segments from y_s rising by Δ, shape (len(y), len(y_s)).

    The line integral of the kernel along a contact's branch (the exact, Goldhirsch-type
    distribution of a contact's stress between two centres):
    (h_g√π/2) [erf((y − y_s)/h_g) − erf((y − y_s − Δ)/h_g)] / (Δ L_x L_z N(y)), and G at y_s
    for a horizontal segment (|Δ| < 1e-9 h_g).
    """
    a = (y[:, None] - y_start[None, :]) / hg
    flat = np.abs(rise) < 1e-9 * hg
    safe = np.where(flat, 1.0, rise)[None, :]
    line = 0.5 * math.sqrt(math.pi) * (erf(a) - erf(a - safe / hg)) / (safe / hg)
    w = np.where(flat[None, :], np.exp(-(a * a)), line)
    return w / (area * normalisation(y, hg, ly))[:, None]


def plane_weights(y: np.ndarray, y_planes: np.ndarray, hg: float,
                  faces: np.ndarray | None = None) -> np.ndarray:
    """Matrix M (len(y), len(y_planes)) with ∫_V G f dv = Σ_j M_ij f̄_j for plane means f̄_j.

    Each plane mean is taken as the mean over its cell [y_j − Δy/2, y_j + Δy/2] (uniform,
    cell-centred planes tiling [0, L_y]; or, with ``faces``, the ny + 1 cell faces of a grid
    stretched in y, cell j = [faces_j, faces_{j+1}]) and G is integrated exactly over the cell:
    M_ij = h_g√π/2 [erf((y_i − y_j + Δy/2)/h_g) − erf((y_i − y_j − Δy/2)/h_g)] / N(y_i).
    The cells tile [0, L_y], so each row sums to 1 (the filter of a constant is exact). Against
    sampling G at the planes (midpoint rule) this removes the ripple 4π²(h_g/Δy)²
    e^{−π²(h_g/Δy)²} of the slope of a filtered linear profile (2e-3 at h_g = Δy).
    """
    if faces is None:
        dy = float(y_planes[1] - y_planes[0]) if len(y_planes) > 1 else 1.0
        a = (y[:, None] - y_planes[None, :]) / hg
        h = 0.5 * dy / hg
        w = erf(a + h) - erf(a - h)
    else:
        w = erf((y[:, None] - faces[None, :-1]) / hg) - erf((y[:, None] - faces[None, 1:]) / hg)
    return w / w.sum(axis=1, keepdims=True)
