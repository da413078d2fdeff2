"""The figures of a sweep record (``bedload plot sweep <runs>/sweep.json``): the rheology
families drawn from the profiles and fits of every case the record names, in the paper's
all-case layout (Figs. 8, 11, 13, 14, 16)."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

from bedload.errors import BedloadError
from bedload.plots import all_families, figure_family
from bedload.rheology.command import read_json_file
from bedload.sweep.results import RECORD_FORMAT

LOGGER = logging.getLogger(__name__)

SWEEP_FIGURES = (("fluid-viscosity", "Fig. 8(a)"), ("beta", "Fig. 8(b, c)"), ("granular", "Fig. 11"),
                 ("mixture-friction", "Fig. 13"), ("mixture-viscosity", "Fig. 14(a)"),
                 ("phi-m", "Fig. 14(b)"), ("mixture-models", "Fig. 16"))
"""(family, the paper's figure) drawn from a sweep record."""


@figure_family("sweep", help="Figs. 8, 11, 13, 14, 16 from a sweep record (<runs>/sweep.json)")
def draw_sweep(paths: Sequence[Path], output: Path) -> list[Path]:
    if len(paths) != 1 or paths[0].suffix != ".json":
        raise BedloadError("figure family 'sweep' takes one sweep record (<runs>/sweep.json)")
    read_json_file(paths[0], "sweep record", (RECORD_FORMAT,))
    families = all_families()
    written: list[Path] = []
    reasons = []
    for family, figure in SWEEP_FIGURES:
        try:
            written += families[family].draw(paths, output)
        except BedloadError as exc:
            reasons.append(f"{family} ({figure}): {exc}")
            LOGGER.warning(f"figure family {family} ({figure}): not drawn ({exc})")
    if not written:
        raise BedloadError(f"{paths[0]}: no figure drawn; {reasons[0]}")
    return written
