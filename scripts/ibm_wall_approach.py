"""IBM resistance of a sphere driven towards a wall in Stokes flow, against Brenner (1961).

The scene ``bedload.scenes.wall_approach``: prints the gap, F/(6πηau) and Brenner's λ at a set
of gaps, to see down to which gap the grid resolves the squeeze film and how the near-contact
force depends on Δt (docs/ibm.md, "Lubrication"; the registered case is ``ibm_wall_approach``).

Run: PYTHONPATH=src python scripts/ibm_wall_approach.py CELLS_PER_D [DT] [converged|enclosed|paper]
"""

import sys

from bedload.coupling import CONVERGED_SCHEME, ENCLOSED_SCHEME, CouplingParameters
from bedload.scenes.wall_approach import approach_forces

GAPS = (0.4, 0.3, 0.2, 0.15, 0.1, 0.07, 0.05, 0.03, 0.02, 0.01)
SCHEMES = {"paper": CouplingParameters(), "converged": CONVERGED_SCHEME,
           "enclosed": ENCLOSED_SCHEME}


def main(cells_per_d: int, dt: float, scheme: str) -> None:
    result = approach_forces(cells_per_d, dt, SCHEMES[scheme], GAPS)
    print("gap/d  F/(6 pi eta a u)  Brenner")
    for gap, force, brenner in zip(result.gaps, result.force, result.brenner, strict=True):
        print(f"{gap:.4f} {force:8.3f} {brenner:8.3f}")
    print(f"{result.steps} steps, wall time {result.wall_s:.0f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]), float(sys.argv[2]) if len(sys.argv) > 2 else 0.02,
         sys.argv[3] if len(sys.argv) > 3 else "paper")
