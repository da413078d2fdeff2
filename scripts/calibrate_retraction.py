"""Calibrate the converged forcing's retraction c_r once (docs/ibm.md "The converged forcing").

K of Zick & Homsy's simple-cubic array at φ = 0.125, d/Δx = 10, with ``[ibm] forcing =
"converged"`` and the α profile centred on R − c_r Δx, averaged over three placements of the
sphere relative to the grid (``OFFSETS``: the drag of a fixed sphere changes by about 1 % with
its placement, and grains move across the grid), for c_r on a grid of 0.01 cells; c_r is the
linear interpolation between the two scanned values that bracket the published K = 4.292.

    python scripts/calibrate_retraction.py      # prints the table and c_r (about 2 min)
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bedload.coupling import CONVERGED_SCHEME
from bedload.scenes.periodic_array import drag_coefficient
from bedload.validation.cases.ibm import zick_homsy_table

SOLID_FRACTION = 0.125
CELLS_PER_D = 10.0
OFFSETS = (0.0, 0.2, 0.4)
RETRACTIONS = np.round(np.arange(0.05, 0.125, 0.01), 2)


def mean_drag(retraction: float) -> float:
    params = replace(CONVERGED_SCHEME, radius_shift=-retraction)
    return float(np.mean([drag_coefficient(SOLID_FRACTION, CELLS_PER_D, params, tolerance=1e-6,
                                           offset=o).K for o in OFFSETS]))


def main() -> None:
    target = zick_homsy_table()[SOLID_FRACTION]
    values = []
    for c in RETRACTIONS:
        values.append(mean_drag(float(c)))
        print(f"c_r = {c:.2f}: mean K = {values[-1]:.4f} (Zick & Homsy {target})", flush=True)
    for i in range(len(values) - 1):
        (c0, k0), (c1, k1) = (RETRACTIONS[i], values[i]), (RETRACTIONS[i + 1], values[i + 1])
        if (k0 - target) * (k1 - target) <= 0:
            print(f"c_r = {c0 + (k0 - target) / (k0 - k1) * (c1 - c0):.4f}")
            return
    raise SystemExit("no scanned c_r brackets the published K")


if __name__ == "__main__":
    main()
