"""IBM resistance of a sphere driven towards a wall in Stokes flow, against Brenner (1961).

A sphere (d = 1) moves at constant speed u = 0.1 towards the bottom wall of a box 4 × 3 × 4 d
(periodic in x, z; ν = 1, Re = 0.1), from a gap of 0.6 d to contact. Printed: the gap, the
hydrodynamic force F/(6πηRu) of eqs. (6)–(7) and Brenner's exact series λ(h),
to see down to which gap the grid resolves the squeeze film and how the near-contact force
depends on Δt (docs/ibm.md, "Lubrication").

Run: PYTHONPATH=src python scripts/ibm_wall_approach.py CELLS_PER_D [DT]   (e.g. 5 0.02)
"""

import math
import sys
import time

import numpy as np

from bedload.coupling import CouplingParameters
from bedload.grid import Grid
from bedload.scenes._ibm_common import coupled_model


def brenner(h: float) -> float:
    """λ = F/(6πηRu) of a sphere approaching a plane wall, centre height h in radii."""
    a = math.acosh(h)
    total = 0.0
    for n in range(1, 400):
        term = n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * (
            (2 * math.sinh((2 * n + 1) * a) + (2 * n + 1) * math.sinh(2 * a))
            / (4 * math.sinh((n + 0.5) * a) ** 2 - (2 * n + 1) ** 2 * math.sinh(a) ** 2) - 1)
        total += term
        if abs(term) < 1e-12:
            break
    return 4.0 / 3.0 * math.sinh(a) * total


def main(cells_per_d: int, dt: float) -> None:
    u, nu, radius, box = 0.1, 1.0, 0.5, (4.0, 3.0, 4.0)
    grid = Grid(tuple(round(b * cells_per_d) for b in box), 1.0 / cells_per_d, (True, False, True))
    model = coupled_model(grid, nu, CouplingParameters(), [1.0], np.array([[2.0, 1.1, 2.0]]),
                          ["prescribed"], velocity=np.array([[0.0, -u, 0.0]]), walls_y=True)
    stokes = 6.0 * math.pi * nu * radius * u
    start = time.perf_counter()
    print("gap/d  F/(6 pi eta R u)  Brenner")
    step = 0
    while True:
        model.time_step(dt)
        step += 1
        gap = float(model.dem.particles.position[0, 1]) - radius
        if gap < 0.004:
            break
        if step % 5 == 0:
            print(f"{gap:.4f} {model.loads.force[0, 1] / stokes:8.3f} {brenner((gap + radius) / radius):8.3f}")
    print(f"wall time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]), float(sys.argv[2]) if len(sys.argv) > 2 else 0.02)
