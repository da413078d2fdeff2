"""Weighted sums of one snapshot and the phase averages built from them (eqs. 12–17, 25).

Per snapshot, the kernel meets the data once (``snapshot_sums``): the grains through G at their
centres (mobile grains only, eqs. 14, 17, 20, 23, 24), their volumes through the sphere integral
(all grains, the fixed half-grains of the rough wall included, eq. 13), and the fluid through the
x-z plane means (eqs. 12, 16). Everything stored is linear in the snapshot's data except the
spatial fluctuation tensors n⟨u'_p ⊗ u'_p⟩^p and ε⟨u' ⊗ u'⟩^f and the convective terms, which
Jackson's averaging defines per instant; the time average of the sums is then taken by the caller.

Names of the sums (arrays over the output heights y, vectors (..., 3), tensors (..., 3, 3)):
``n``, ``n_u``, ``n_upup``, ``n_fh``, ``n_sf``, ``n_sc``, ``phi``, ``p_conv`` (the particle-phase
convective vector ⟨u_py⟩^p ∂⟨u_p⟩^p/∂y), ``n_vol`` (n⟨V_p⟩, the grains' volume at their
centres), ``n_sc_line`` (the contact stress along the branches, NaN without contact lists),
and with planes ``eps_ibm``, ``eps_u``, ``eps_upup``, ``eps_p``, ``eps_tau``, ``f_conv``
(⟨u_y⟩^f ∂⟨u⟩^f/∂y).
"""

from __future__ import annotations

import math

import numpy as np

from bedload.upscaling.kernels import point_weights, segment_weights, sphere_weights
from bedload.upscaling.source import RunSource, Snapshot


def phase_average(total: np.ndarray, weight: np.ndarray, floor: float) -> np.ndarray:
    """⟨f⟩ = total / weight where weight > floor, NaN elsewhere (no grains, no fluid)."""
    weight = np.asarray(weight)
    shape = weight.shape + (1,) * (np.ndim(total) - weight.ndim)
    w = weight.reshape(shape)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(w > floor, total / np.where(w > floor, w, 1.0), np.nan)


def number_floor(src: RunSource) -> float:
    """Number density below which particle-phase averages are undefined (φ ≲ 1e-6)."""
    return 1e-6 / (math.pi * src.d**3 / 6.0)


def _convective(avg: np.ndarray, y: np.ndarray) -> np.ndarray:
    """⟨u_y⟩ ∂⟨u_i⟩/∂y for a velocity profile avg of shape (ny, 3)."""
    grad = np.gradient(avg, y, axis=0, edge_order=2)
    return avg[:, 1:2] * grad


def snapshot_sums(src: RunSource, snap: Snapshot, y: np.ndarray, hg: float,
                  planes_matrix: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Kernel-weighted sums of one snapshot at heights y (see the module docstring).

    planes_matrix: ``src.plane_weights(y, hg)``, the same for every snapshot.
    """
    ly, area = src.box[1], src.area
    pos = snap.particles["position"]
    mob = src.mobile
    w = point_weights(y, pos[mob, 1], hg, ly, area)
    out: dict[str, np.ndarray] = {}
    out["phi"] = sphere_weights(y, pos[:, 1], 0.5 * src.diameter, hg, ly, area).sum(axis=1)
    out["n"] = w.sum(axis=1)
    vel = snap.particles["velocity"][mob]
    out["n_u"] = w @ vel
    n_uu = np.einsum("yp,pi,pj->yij", w, vel, vel)
    u_p = phase_average(out["n_u"], out["n"], number_floor(src))
    # where there are (next to) no grains the fluctuation and convection vanish with n; zeros,
    # not NaN, keep one empty snapshot from spoiling the time average at that height
    mean_sq = out["n"][:, None, None] * u_p[:, :, None] * u_p[:, None, :]
    out["n_upup"] = np.nan_to_num(n_uu - mean_sq)
    out["p_conv"] = np.nan_to_num(_convective(u_p, y))
    for key, name in (("n_fh", "force_hydro"), ("n_sf", "stresslet"), ("n_sc", "contact_moment")):
        data = snap.particles[name]
        shape = (len(y), 3) if key == "n_fh" else (len(y), 3, 3)
        if data is not None:
            out[key] = np.tensordot(w, data[mob], axes=(1, 0))
        elif key == "n_fh" or not mob.any():
            # no fluid in the run (DEM only): no force on the grains; no grains: no sums
            out[key] = np.zeros(shape)
        else:
            out[key] = np.full(shape, np.nan)
    volume = math.pi * src.diameter[mob] ** 3 / 6.0
    out["n_vol"] = w @ volume
    out["n_sc_line"] = contact_line_sum(src, snap, y, hg)
    if snap.planes is not None and src.y_planes is not None:
        m = src.plane_weights(y, hg) if planes_matrix is None else planes_matrix
        pl = snap.planes
        out["eps_ibm"] = m @ pl["eps"]
        out["eps_u"] = m @ pl["eps_u"]
        eps_uu = np.tensordot(m, pl["eps_uu"], axes=(1, 0))
        u_f = phase_average(out["eps_u"], out["eps_ibm"], 1e-12)
        out["eps_upup"] = eps_uu - out["eps_u"][:, :, None] * u_f[:, None, :]
        out["eps_p"] = m @ pl["eps_p"]
        out["eps_tau"] = np.tensordot(m, pl["eps_tau"], axes=(1, 0))
        out["f_conv"] = _convective(u_f, y)
    return out


def contact_line_sum(src: RunSource, snap: Snapshot, y: np.ndarray, hg: float) -> np.ndarray:
    """Σ_c f^c ⊗ b^c ∫_0^1 G(y, y_i + s b^c_y) ds over the contacts touching a mobile grain:
    the contact stress with each contact spread along its branch instead of lumped at the
    grains' centres (eq. 24). Its divergence balances Σ_p G(y, y_p) Σ_q f^{pq} exactly where
    the kernel is translation invariant (off the walls). NaN without a contact list."""
    if snap.contacts is None:
        return np.full((len(y), 3, 3), np.nan)
    pairs = snap.contacts["pairs"].astype(np.int64)
    if len(pairs) == 0:
        return np.zeros((len(y), 3, 3))
    i, j = pairs[:, 0], pairs[:, 1]
    keep = src.mobile[i] | ((j >= 0) & src.mobile[np.maximum(j, 0)])
    force, branch = snap.contacts["force"][keep], snap.contacts["branch"][keep]
    start = snap.particles["position"][i[keep], 1]
    w = segment_weights(y, start, branch[:, 1], hg, src.box[1], src.area)
    return np.einsum("yc,ca,cb->yab", w, force, branch)


def granular_flux(src: RunSource, snap: Snapshot) -> float:
    """q = Σ_p V_p u_px / (L_x L_z) over the mobile grains (volume flux per unit width)."""
    vol = math.pi * src.diameter[src.mobile] ** 3 / 6.0
    return float(vol @ snap.particles["velocity"][src.mobile, 0] / src.area)


def volume_velocity(phi: np.ndarray, u_p: np.ndarray, eps_u_f: np.ndarray) -> np.ndarray:
    """⟨u⟩ = φ⟨u_p⟩^p + ε⟨u⟩^f (the velocity of eqs. 50 and 54); ε⟨u⟩^f is the fluid sum."""
    return phi * np.nan_to_num(u_p) + eps_u_f


def mixture_velocity(phi: np.ndarray, u_p: np.ndarray, eps: np.ndarray, u_f: np.ndarray,
                     rho_p: float, rho_f: float) -> np.ndarray:
    """⟨u⟩^m = (ρ_p φ⟨u_p⟩^p + ρ_f ε⟨u⟩^f) / (ρ_p φ + ρ_f ε), eq. (25)."""
    return (rho_p * phi * np.nan_to_num(u_p) + rho_f * eps * u_f) / (rho_p * phi + rho_f * eps)


def bed_height(y: np.ndarray, phi: np.ndarray, u_p: np.ndarray, at_rest_speed: float
               ) -> tuple[float, str]:
    """h_bed as the barycentre of the granular flux ∫ y φ u_p dy / ∫ φ u_p dy (Fig. 1d).

    A bed at rest (|⟨u_px⟩^p| <= at_rest_speed wherever φ >= 0.025, e.g. a settled DEM bed
    with residual creep) has no meaningful flux barycentre: the height where φ falls to half
    its maximum is returned instead. The second value says which definition was used.
    """
    grains = phi >= 0.025
    moving = grains.any() and np.nanmax(np.abs(np.where(grains, u_p, 0.0))) > at_rest_speed
    flux = phi * np.nan_to_num(u_p)
    total = np.trapezoid(flux, y)
    if moving and total > 0:
        return float(np.trapezoid(y * flux, y) / total), "flux barycentre"
    if not np.nanmax(phi) > 0:  # no grains at all
        return float("nan"), "no grains"
    half = 0.5 * np.nanmax(phi)
    above = np.nonzero(phi >= half)[0]
    return float(y[above[-1]]) if len(above) else float("nan"), "phi half-maximum"
