"""The stresslet a resolved flow carries, from a surface integral around a particle.

For a rigid particle in Stokes flow, any closed surface S′ in the fluid around it gives the
particle's stresslet (Batchelor 1970, J. Fluid Mech. 41, 545, eq. 2.13):

    S_ij = ∫_S′ [½ (r_i σ_jk + r_j σ_ik) n_k − η (u_i n_j + u_j n_i)] dS,

symmetric traceless part; r = x − x_p, σ = −p I + η (∇u + ∇uᵀ), n the outward normal. The
second term removes the fluid between the particle and S′ (∫_V 2ηE dV), and vanishes on the
particle itself for a rigid-body motion; an undisturbed linear flow gives zero. The immersed
boundary reports a stresslet from its forcing integrals (``CoupledModel.stresslets``); this is
the independent reading of the flow outside the forcing shell (issue 14's check). At finite
Reynolds number the difference between two surfaces is the inertial term
∫ ρ (u·∇u) ⊗ r dV between them, which the caller can bound by comparing two radii.

Fields are the grid's staggered arrays with their ghost layer (``bedload.grid``): each is
sampled trilinearly at its own nodes, and the velocity gradient is the second-order central
difference on each component's nodes, sampled the same way. The surface is a sphere of radius
``radius`` with a Gauss–Legendre rule in cos θ times a uniform rule in the azimuth.
"""

from __future__ import annotations

import numpy as np

from bedload.grid import Grid

POLAR_NODES = 32
AZIMUTH_NODES = 64


def sphere_rule(radius: float, polar: int = POLAR_NODES,
                azimuth: int = AZIMUTH_NODES) -> tuple[np.ndarray, np.ndarray]:
    """(unit normals (m, 3), area weights (m,)) of a sphere of ``radius``: Gauss–Legendre in
    cos θ, uniform in φ (exact for spherical harmonics of degree below min(2 polar, azimuth))."""
    mu, w_mu = np.polynomial.legendre.leggauss(polar)
    phi = (np.arange(azimuth) + 0.5) * (2.0 * np.pi / azimuth)
    sin_theta = np.sqrt(1.0 - mu**2)
    normals = np.stack([np.outer(sin_theta, np.cos(phi)), np.outer(mu, np.ones(azimuth)),
                        np.outer(sin_theta, np.sin(phi))], axis=-1).reshape(-1, 3)
    weights = np.outer(w_mu, np.full(azimuth, 2.0 * np.pi / azimuth)).reshape(-1) * radius**2
    return normals, weights


def sample(field: np.ndarray, grid: Grid, component: int | None, points: np.ndarray) -> np.ndarray:
    """Trilinear interpolation of a ghosted ``field`` (velocity ``component`` 0–2, or None for
    the pressure) at ``points`` (m, 3) inside the grid's ghosted extent."""
    index = np.empty_like(points)
    for axis in range(3):
        offset = 1.0 if axis == component else 0.5
        index[:, axis] = points[:, axis] / grid.dx + offset
    low = np.floor(index).astype(np.int64)
    frac = index - low
    shape = np.array(field.shape)
    if np.any(low < 0) or np.any(low + 1 >= shape):
        raise ValueError("a sample point lies outside the field's ghosted extent")
    out = np.zeros(points.shape[0])
    for corner in range(8):
        bits = [(corner >> axis) & 1 for axis in range(3)]
        weight = np.ones(points.shape[0])
        for axis, bit in enumerate(bits):
            weight *= frac[:, axis] if bit else 1.0 - frac[:, axis]
        out += weight * field[low[:, 0] + bits[0], low[:, 1] + bits[1], low[:, 2] + bits[2]]
    return out


def surface_stresslet(grid: Grid, velocity: tuple[np.ndarray, np.ndarray, np.ndarray],
                      pressure: np.ndarray, viscosity: float, centre: np.ndarray,
                      radius: float) -> np.ndarray:
    """Symmetric traceless stresslet (3, 3) of the flow through the sphere of ``radius``
    about ``centre`` (module docstring): velocity and pressure with their ghosts filled."""
    normals, weights = sphere_rule(radius)
    r = radius * normals
    points = np.asarray(centre, dtype=np.float64)[None, :] + r
    u = np.stack([sample(velocity[c], grid, c, points) for c in range(3)], axis=1)
    gradient = np.empty((points.shape[0], 3, 3))  # [q, i, j] = ∂u_i/∂x_j
    for i in range(3):
        for j, derivative in enumerate(np.gradient(velocity[i], grid.dx)):
            gradient[:, i, j] = sample(derivative, grid, i, points)
    p = sample(pressure, grid, None, points)
    sigma = -p[:, None, None] * np.eye(3) + viscosity * (gradient + gradient.transpose(0, 2, 1))
    traction = np.einsum("qjk,qk->qj", sigma, normals)
    moment = 0.5 * (np.einsum("qi,qj->qij", r, traction) + np.einsum("qj,qi->qij", r, traction))
    removed = viscosity * (np.einsum("qi,qj->qij", u, normals) + np.einsum("qj,qi->qij", u, normals))
    s = np.einsum("q,qij->ij", weights, moment - removed)
    return s - np.trace(s) / 3.0 * np.eye(3)
