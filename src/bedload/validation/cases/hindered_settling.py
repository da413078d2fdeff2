"""Hindered settling of a free sphere in a triply periodic cube against Hasimoto's series
(issue 14, gate 5; scene ``periodic_settling``).

At steady state the settling sphere's K = (r − 1) ρ_f g V_p/(6π η a U) is the drag coefficient
of a simple-cubic array (the scene's docstring), for which Hasimoto (1959) gave the dilute
series and Sangani & Acrivos (1982) its next terms:

    1/K = 1 − 1.7601 φ^{1/3} + φ − 1.5593 φ² + 3.9799 φ^{8/3} − 3.0734 φ^{10/3},

within 1e-3 of Zick & Homsy's exact K at φ = 0.027 and 0.064 (``tests/validation``), so its
truncation is far below the tolerance. Tolerance: 5 % of K at every φ = 0.01–0.05 (the issue's),
written before the runs, for each scheme: the paper's, the bedload scene's and the converged
forcing (with its frozen retraction, ``CONVERGED_SCHEME``, and in its dense-bed form,
``CAPPED_SCHEME``), at d/Δx = 10 in the full form.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bedload.coupling import (
    BEDLOAD_SCHEME,
    CAPPED_HYDRO_SCHEME,
    CAPPED_SCHEME,
    CONVERGED_SCHEME,
    HYDRO_SCHEME,
    CouplingParameters,
)
from bedload.scenes.periodic_settling import hindered_settling
from bedload.validation import Record, compare, validation_case

CASE = "ibm_hindered_settling"
TOLERANCE = 0.05
SOURCE = ("Hasimoto (1959), J. Fluid Mech. 5, 317-328; Sangani & Acrivos (1982), Int. J. "
          "Multiphase Flow 8, 343-360, eq. (3.9) with their simple-cubic coefficients")
COEFFICIENTS = ((1.0, 0.0), (-1.7601, 1.0 / 3.0), (1.0, 1.0), (-1.5593, 2.0),
                (3.9799, 8.0 / 3.0), (-3.0734, 10.0 / 3.0))
"""(c, e) of 1/K = Σ c φ^e (module docstring)."""
DENSITY_RATIO = 2.0
SETTLING_REYNOLDS = 0.01
"""r and V_s d/ν of the runs: a heavy grain in Stokes flow."""
SCHEMES = {"paper": CouplingParameters(), "bedload": BEDLOAD_SCHEME, "converged": CONVERGED_SCHEME,
           "converged, capped": CAPPED_SCHEME, "converged, hydrodynamic virtual mass": HYDRO_SCHEME,
           "converged, capped, hydrodynamic virtual mass": CAPPED_HYDRO_SCHEME}


def hasimoto_k(phi: float) -> float:
    """K of the simple-cubic array from the series of the module docstring."""
    return 1.0 / sum(c * phi**e for c, e in COEFFICIENTS)


@validation_case(
    CASE,
    title="A free sphere settling in a triply periodic cube: hindered settling against "
    "Hasimoto's series",
    reference_source=SOURCE,
    tolerance_note=f"K within {TOLERANCE:.0%} of the series at every φ (issue 14, gate 5)",
    config="configs/validation/ibm_hindered_settling.toml",
    topic="ibm",
    quick={"cells_per_d": 5, "solid_fractions": [0.05], "schemes": ["converged"]},
    full={"cells_per_d": 10, "solid_fractions": [0.01, 0.03, 0.05], "schemes": list(SCHEMES)},
)
def hindered(form: Mapping[str, Any]) -> list[Record]:
    records = []
    for scheme in form["schemes"]:
        for phi in form["solid_fractions"]:
            result = hindered_settling(phi, form["cells_per_d"], SCHEMES[scheme],
                                       density_ratio=DENSITY_RATIO,
                                       settling_reynolds=SETTLING_REYNOLDS)
            records.append(compare(
                CASE, f"K at phi = {phi:g}, {scheme}", "relative", result.K, hasimoto_k(phi),
                TOLERANCE, SOURCE, resolution=round(result.cells_per_d, 2), wall_s=result.wall_s,
                parameters={"scheme": scheme, "solid_fraction": phi, "density_ratio": DENSITY_RATIO,
                            "settling_reynolds": SETTLING_REYNOLDS, "cells_per_side": result.cells_per_side,
                            "steps": result.steps, "converged": result.converged,
                            "V_p/V_s (zero volume flux)": 1.0 / result.K}))
    return records
