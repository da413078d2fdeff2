"""The reproduction cases of ``bedload.reproduction`` as validation cases.

Full form: the whole chain of ``bedload reproduce CASE`` (hours; it resumes a run that an
earlier sitting left, and writes docs/reproduction/). Quick form: the same chain on the case's
small box, in a temporary folder, with the plumbing records of ``plumbing_records``.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bedload.reproduction.cases import CASES, PAPER, ReproductionCase, repository_root
from bedload.reproduction.pipeline import reproduce
from bedload.validation import Record, validation_case


def _register(case: ReproductionCase) -> None:
    @validation_case(
        case.validation_name,
        title=case.title,
        reference_source=f"{PAPER}: the values it reports for this case (docs/reproduction.md)",
        tolerance_note="bands fixed before the runs: beta ±0.15, "
        "phi_c ±0.015, mu1 ±0.05, mu2 ±0.1, eta_eq_f and eta_eq_m at phi = 0.3 within 15 %, "
        "zeta_b <= 7.3 % of rho_f g away from the walls; quick form: grain volume within 2 %, "
        "flux within 5 % (kernel truncation at the box ends, trapezoid rule on the profile grid)",
        config=case.config,
        topic="reproduction",
        quick={"small_box": True, "box": case.quick_overrides["geometry"]["box"],
               "window": list(case.quick_window)},
        full={"small_box": False, "window": list(case.window), "samples": case.samples,
              "hg": list(case.hg)},
    )
    def run(form: Mapping[str, Any]) -> list[Record]:
        """``small_box``: the chain's own quick form (``reproduce``), in a temporary folder; the
        other entries show what the case object holds, where the chain reads them."""
        if form["small_box"]:
            with tempfile.TemporaryDirectory() as tmp:
                records, _ = reproduce(case, True, Path(tmp), None)
            return records
        runs = repository_root() / "runs" / "reproduction"
        records, _ = reproduce(case, False, runs, repository_root() / "docs" / "reproduction")
        return records


for _case in CASES.values():
    _register(_case)
