"""A sphere driven at constant speed towards a plane wall in Stokes flow, against Brenner (1961).

A sphere (d = 1) moves at u = 0.1 towards the bottom wall of a box 4 × 3 × 4 d (periodic in x
and z, walls at y = 0 and 3 d; ν = 1, ρ_f = 1, Re = u d/ν = 0.1) from a gap of 0.6 d to
contact. Measured: the hydrodynamic force of eqs. (6)–(7) as F/(6π η a u) at set gaps,
interpolated linearly in the gap between steps, beside Brenner's exact λ(h) for a sphere
approaching a plane wall in unbounded fluid (h the centre height in radii). The box's other
wall and the periodic images raise the drag by a few per cent at every gap, so comparisons
divide by the ratio F/λ at the largest gap (``box_factor``).

No ``bedload run`` kind: the validation case ``ibm_wall_approach`` and
``scripts/ibm_wall_approach.py`` call ``approach_forces``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bedload.coupling import CoupledModel, CouplingParameters
from bedload.grid import Grid
from bedload.scenes._ibm_common import coupled_model

BOX = (4.0, 3.0, 4.0)
START_GAP = 0.6
SPEED = 0.1


def brenner_resistance(height: float) -> float:
    """λ = F/(6π η a u) of a sphere approaching a plane wall, centre height ``height`` in radii
    (Brenner 1961, Chem. Eng. Sci. 16, 242, eq. 2.19; the series summed to a term below 1e-12)."""
    a = math.acosh(height)
    total = 0.0
    for n in range(1, 400):
        term = n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * (
            (2 * math.sinh((2 * n + 1) * a) + (2 * n + 1) * math.sinh(2 * a))
            / (4 * math.sinh((n + 0.5) * a) ** 2 - (2 * n + 1) ** 2 * math.sinh(a) ** 2) - 1)
        total += term
        if abs(term) < 1e-12:
            break
    return 4.0 / 3.0 * math.sinh(a) * total


@dataclass(frozen=True)
class WallApproach:
    """F/(6π η a u) at ``gaps`` (d) and Brenner's λ there, with the cost of the run."""

    gaps: tuple[float, ...]
    force: tuple[float, ...]
    brenner: tuple[float, ...]
    steps: int
    wall_s: float


def approach_model(cells_per_d: int, params: CouplingParameters) -> CoupledModel:
    """The coupled model of the module docstring at its start."""
    grid = Grid(tuple(round(b * cells_per_d) for b in BOX), 1.0 / cells_per_d, (True, False, True))
    start = np.array([[0.5 * BOX[0], START_GAP + 0.5, 0.5 * BOX[2]]])
    return coupled_model(grid, 1.0, params, [1.0], start, ["prescribed"],
                         velocity=np.array([[0.0, -SPEED, 0.0]]), walls_y=True)


def approach_forces(cells_per_d: int, dt: float, params: CouplingParameters,
                    gaps: Sequence[float]) -> WallApproach:
    """Step the approach with the fixed Δt ``dt`` and read F/(6π η a u) at each of ``gaps``
    (descending, d), linearly between the two steps that bracket the gap."""
    model = approach_model(cells_per_d, params)
    radius = 0.5
    stokes = 6.0 * math.pi * radius * SPEED
    remaining = sorted(gaps, reverse=True)
    forces: list[float] = []
    previous = (START_GAP, math.nan)
    steps = 0
    start = time.perf_counter()
    while remaining:
        model.time_step(dt)
        steps += 1
        gap = float(model.dem.particles.position[0, 1]) - radius
        force = float(model.loads.force[0, 1]) / stokes
        while remaining and gap <= remaining[0]:
            w = (previous[0] - remaining[0]) / (previous[0] - gap)
            forces.append(force if math.isnan(previous[1]) else previous[1] + w * (force - previous[1]))
            remaining.pop(0)
        previous = (gap, force)
    ordered = tuple(sorted(gaps, reverse=True))
    return WallApproach(ordered, tuple(forces),
                        tuple(brenner_resistance((g + radius) / radius) for g in ordered),
                        steps, time.perf_counter() - start)


def box_factor(result: WallApproach) -> float:
    """F/λ at the largest gap: the box's walls and images on the drag, divided out."""
    return result.force[0] / result.brenner[0]
