"""The surface-integral stresslet (``bedload.ibm.surface``) on the exact Stokes flow around a
sphere held in a pure strain (Batchelor 1967, §4.11): (20/3)π η a³ E at every radius, and zero
for the undisturbed linear flow."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bedload.grid import Grid
from bedload.ibm.surface import surface_stresslet

A, ETA, CELLS, DX = 0.5, 1.3, 56, 0.05
STRAIN = np.array([[0.0, 0.5, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])


def strain_flow(x: np.ndarray, disturbed: bool) -> tuple[np.ndarray, np.ndarray]:
    """(u, p) at points x (…, 3) relative to the sphere's centre: u = E·x, p = 0 undisturbed;
    with the sphere, u = E·x (1 − a⁵/r⁵) − (5/2) (x·E·x) x (a³/r⁵ − a⁵/r⁷),
    p = −5η a³ (x·E·x)/r⁵."""
    r = np.linalg.norm(x, axis=-1)[..., None]
    xex = np.einsum("...j,jk,...k->...", x, STRAIN, x)[..., None]
    ex = np.einsum("ij,...j->...i", STRAIN, x)
    if not disturbed:
        return ex, np.zeros(x.shape[:-1])
    u = ex * (1 - A**5 / r**5) - 2.5 * xex * x * (A**3 / r**5 - A**5 / r**7)
    return u, -5.0 * ETA * A**3 * xex[..., 0] / r[..., 0] ** 5


def fields(grid: Grid, centre: np.ndarray, disturbed: bool):
    def at(component):
        mesh = np.broadcast_arrays(*grid.mesh(component))
        return np.stack(mesh, axis=-1) - centre
    velocity = tuple(np.ascontiguousarray(strain_flow(at(c), disturbed)[0][..., c]) for c in range(3))
    return velocity, strain_flow(at(None), disturbed)[1]


@pytest.mark.parametrize("radius", [0.7, 1.0])
def test_the_stresslet_of_a_sphere_in_pure_strain(radius):
    grid = Grid((CELLS,) * 3, DX, (True, True, True))
    centre = np.full(3, 0.5 * CELLS * DX) + 0.0123  # off the grid's nodes
    velocity, pressure = fields(grid, centre, disturbed=True)
    s = surface_stresslet(grid, velocity, pressure, ETA, centre, radius)
    expected = 20.0 / 3.0 * math.pi * ETA * A**3 * STRAIN
    # Tolerance fixed before the run: trilinear sampling and central differences at
    # Δx = a/10 are second order, (Δx/r)² ≈ 5e-3 of the gradients' scale, partly cancelling
    # over the sphere; 1e-3 of the stresslet
    np.testing.assert_allclose(s, expected, rtol=0, atol=1e-3 * expected[0, 1])


def test_an_undisturbed_linear_flow_carries_no_stresslet():
    grid = Grid((CELLS,) * 3, DX, (True, True, True))
    centre = np.full(3, 0.5 * CELLS * DX)
    velocity, pressure = fields(grid, centre, disturbed=False)
    s = surface_stresslet(grid, velocity, pressure, ETA, centre, 0.8)
    assert np.abs(s).max() < 1e-12
