"""The ladder's cases: a Table I config, its resolved reproductions, rung 1's protocol.

A ``LadderCase`` names the resolved config of a Table I case (``configs/table1/``), the
reproduction cases (``bedload.reproduction.cases``) that ran it resolved, coarsest first, or its
run in the Table I sweep (``bedload sweep``), and the length of its rung-1 run. Rung 1 is the config with its scene kind switched to
``bedload_unresolved`` (decision 55), rung 0 the same cell solved by ``bedload.continuum``.
A rung-1 run shorter than the paper's 1300/Γ̇ averages over the same share of its run
(decision 38, ``bedload.sweep.tasks.averaging_window``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bedload.reproduction.cases import repository_root
from bedload.sweep.tasks import averaging_window

PAPER_T_END = 1300.0
"""The paper's run length, in 1/Γ̇ (Sec. II C)."""

PAPER_SAMPLES = 150
"""Snapshots the paper averages (Sec. II C: [550, 1300]/Γ̇, 5/Γ̇ apart)."""

RUNG1_KIND = "bedload_unresolved"


SHORTENED = ("Shorter than the paper's 1300/Γ̇: the ladder's rung-1 runs shared the two cores "
             "of one sitting with the Table I sweep's runs (decision 98).")


@dataclass(frozen=True)
class LadderCase:
    """One case of the ladder (module docstring)."""

    name: str
    config: str
    """The resolved (``bedload_couette``) config, relative to the repository root."""
    title: str
    resolved: tuple[str, ...] = ()
    """Reproduction cases of this config, coarsest first; the last one present is the reference."""
    rung1_t_end: float = PAPER_T_END
    rung1_reason: str = ""
    """Why rung 1 runs shorter than the paper's protocol, with the measured cost behind it."""
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    sweep: str = ""
    """The case's run in ``bedload sweep``'s runs folder (``<config stem>_dx<N>``): the resolved
    reference of a case without reproductions."""

    def config_path(self) -> Path:
        return repository_root() / self.config

    @property
    def rung1_name(self) -> str:
        """File stem of the rung-1 run and its profiles in the runs folder."""
        return f"{self.name}_rung1"

    def rung1_window(self) -> tuple[float, float]:
        """The averaging window of rung 1 (decision 38)."""
        return averaging_window(self.rung1_t_end)


CASES = {
    case.name: case
    for case in (
        LadderCase("rep1_theta067", "configs/table1/rep1_theta0.67.toml",
                   "Reference case Re_p = 1, θ = 0.67",
                   resolved=("rep1_theta067_dx5", "rep1_theta067_dx10_from_dx5"),
                   rung1_t_end=200.0, rung1_reason=SHORTENED),
        LadderCase("rep10_theta067", "configs/table1/rep10_theta0.67.toml",
                   "Table I case Re_p = 10, θ = 0.67", rung1_t_end=300.0,
                   rung1_reason=SHORTENED),
        LadderCase("rep1_theta033", "configs/table1/rep1_theta0.33.toml",
                   "Table I case Re_p = 1, θ = 0.33", rung1_t_end=100.0, rung1_reason=SHORTENED,
                   sweep="rep1_theta0.33_dx5"),
        LadderCase("rep01_theta067", "configs/table1/rep0.1_theta0.67.toml",
                   "Table I case Re_p = 0.1, θ = 0.67", rung1_t_end=50.0,
                   rung1_reason=SHORTENED, sweep="rep0.1_theta0.67_dx5"),
    )
}
"""Every ladder case by name (the reference case first)."""
