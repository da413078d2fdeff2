"""Rung 0 against the laminar bedload experiments the paper cites (``bedload ladder --experiments``).

The experiments are pressure-driven channel flows, not the paper's Couette cell; rung 0
(``bedload.continuum``) is mapped onto them through the fluid's shear stress at the bed
(decision 80): θ is the experiment's Shields number, the bed shear stress of the clear fluid's
plane Poiseuille flow over its height h_f, and rung 0 carries that stress uniformly through the
bed (eq. 53 with no body force along x); Re_p = ρ_f (τ_b/η_f) d²/η_f = θ Ga² (the Galileo number
of Table I's caption, Ga² = Re_p/θ) and r the experiment's density ratio; the laws are the
paper's (Sec. IV B, eqs. 37, 38; β from eq. 51). The measured quantity is q_v = ∫ u_p dy, the
particle velocity profile integrated over the depth, over the flow rate q_f = Re_b ν; rung 0's is
∫ u dy over the heights where φ ≥ ``BED_EDGE`` (``continuum.bed_fluxes``), so that
q_v/q_f = q_v Re_p/Re_b in rung 0's units (d, 1/Γ̇, ρ_f, where ν = 1/Re_p).

The values come from ``data/reference/aussillous_2013_steady_cases.csv`` (each with its table or
equation); ``EXPERIMENTS`` says, for each cited experiment, where its values come from or why
there are none. The record is ``docs/ladder/experiments/experiments.json``; docs/ladder.md shows
it (``bedload.ladder.report``).
"""

from __future__ import annotations

import csv
import json
import math
import os
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bedload.continuum import Cell, MixtureLaws, bed_fluxes
from bedload.data import REFERENCE_DIR
from bedload.errors import BedloadError
from bedload.ladder.records import RUNG0_REPEATS
from bedload.ladder.records import read_record as read_ladder_record
from bedload.rheology import laws

DATA_FILE = REFERENCE_DIR / "aussillous_2013_steady_cases.csv"

RECORD_FORMAT = "bedload-ladder-experiments"

BED_EDGE = 0.05
"""φ below which rung 0's heights are not counted in q_v: the top of the bed of Biegert et al.
(2017), Sec. 6.1 (h_f starts where the particle volume fraction falls below 0.05)."""

STATIC_DEPTH = 4.0
"""Rung 0's bed under the experiments holds this many times the grains whose weight the stress
can shear (bottom pressure STATIC_DEPTH τ/μ₁): its bottom is static, as an experiment's deep bed."""

CURVE_POINTS = 41


@dataclass(frozen=True)
class Experiment:
    """A laminar bedload experiment the paper cites: its publication, where its values come
    from (a file of ``data/reference/``) or, if none, why."""

    key: str
    short: str
    citation: str
    data_file: str | None = None
    values_from: str = ""
    why_none: str = ""


NOT_FOUND = ("its text was not at hand for this comparison, nor a source that prints its values; "
             "no tabulated flux or stated fit with its coefficients could be read, and values "
             "read by eye off a figure or recalled are not used")

EXPERIMENTS = (
    Experiment("aussillous_2013", "Aussillous et al. (2013)",
               "Aussillous, Chauchat, Pailha, Médale & Guazzelli (2013), J. Fluid Mech. 736, 594",
               data_file=DATA_FILE.name,
               values_from="its four steady-state cases as printed by Biegert, Vowinckel & "
                           "Meiburg (2017), J. Comput. Phys. (arXiv:1608.03566v3), Tables 3–5"),
    Experiment("charru_2004", "Charru et al. (2004)",
               "Charru, Mouilleron & Eiff (2004), J. Fluid Mech. 519", why_none=NOT_FOUND),
    Experiment("ouriemi_2009", "Ouriemi et al. (2009)",
               "Ouriemi, Aussillous & Guazzelli (2009), J. Fluid Mech. 636",
               why_none=NOT_FOUND),
)


def read_values(path: Path = DATA_FILE) -> list[dict[str, Any]]:
    """The rows of a reference file of this layout (key, case, value, spread, low, high, kind,
    source), numbers as floats and empty fields as None."""
    with path.open(newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    numeric = ("value", "spread", "low", "high")
    return [{k: (float(v) if v.strip() else None) if k in numeric else v for k, v in r.items()}
            for r in rows]


def _value(rows: list[dict[str, Any]], key: str, case: str = "") -> dict[str, Any]:
    for r in rows:
        if r["key"] == key and r["case"] == case:
            return r
    raise BedloadError(f"{DATA_FILE.name}: no {key!r} for case {case or '(all)'!r}")


def rung0_velocity_flux(theta: float, ga: float, density_ratio: float, repeats: int = 1,
                        phi_edge: float = BED_EDGE) -> dict[str, float]:
    """Rung 0 under the bed shear stress of Shields number ``theta`` (module docstring): Re_p, β,
    q_v/ν (= ∫ u dy over φ ≥ ``phi_edge``, in units of ν), q/ν and the median wall time of
    ``repeats`` solves."""
    re_p = theta * ga**2
    eta_f = 1.0 / re_p
    weight = 1.0 / (theta * re_p)      # (ρ_p − ρ_f) g in units ρ_f Γ̇² / d
    tau = eta_f                        # the clear fluid's stress η_f Γ̇, with Γ̇ = τ_b/η_f
    law = MixtureLaws(beta=float(laws.beta_from_re_theta(re_p, theta, density_ratio)))
    # only η_f, the weight, ρ_p and the grain volume enter bed_fluxes: no lid, no box height
    cell = Cell(eta_f=eta_f, buoyant_weight=weight, rho_p=density_ratio, height=math.inf,
                lid_speed=math.nan, grain_height=STATIC_DEPTH * tau / (law.mu1 * weight))
    walls = []
    for _ in range(repeats):
        clock = time.perf_counter()
        flux, velocity = bed_fluxes(tau, cell, law, phi_edge=phi_edge)
        walls.append(time.perf_counter() - clock)
    return {"Re_p": re_p, "beta": law.beta, "q_v/nu": velocity * re_p, "q/nu": flux * re_p,
            "wall_s": statistics.median(walls)}


def case_entry(rows: list[dict[str, Any]], case: str, ga: float,
               density_ratio: float) -> dict[str, Any]:
    """One experiment's values beside rung 0's at its Shields number and at the ends of its
    printed spread."""
    re_b = _value(rows, "Re_b", case)["value"]
    shields = _value(rows, "Shields", case)
    measured = _value(rows, "q_v/q_f", case)
    thetas = (shields["value"] - shields["spread"], shields["value"],
              shields["value"] + shields["spread"])
    rung0 = [rung0_velocity_flux(t, ga, density_ratio, RUNG0_REPEATS if t == shields["value"]
                                 else 1) for t in thetas]
    predicted = [r["q_v/nu"] / re_b for r in rung0]
    whole = rung0_velocity_flux(shields["value"], ga, density_ratio, phi_edge=0.0)
    return {
        "case": case, "Re_b": re_b, "h_f/D_p": _value(rows, "h_f/D_p", case)["value"],
        "h_f/D_p spread": _value(rows, "h_f/D_p", case)["spread"],
        "theta": shields["value"], "theta_spread": shields["spread"],
        "measured": {"q_v/q_f": measured["value"], "low": measured["low"],
                     "high": measured["high"], "source": measured["source"]},
        "rung0": {"Re_p": rung0[1]["Re_p"], "beta": rung0[1]["beta"],
                  "q_v/q_f": predicted[1], "q_v/q_f at theta -+ spread": [predicted[0], predicted[2]],
                  "q_v/q_f, every height with grains": whole["q_v/nu"] / re_b,
                  "q/q_f": rung0[1]["q/nu"] / re_b, "wall_s": rung0[1]["wall_s"],
                  "ratio": predicted[1] / measured["value"]},
    }


def build_record() -> dict[str, Any]:
    """Every experiment of ``EXPERIMENTS``: its cases against rung 0 where it has values, and
    rung 0's q_v/ν over the span of their Shields numbers (the chart's curve)."""
    rows = read_values()
    ga = _value(rows, "Ga")["value"]
    density_ratio = _value(rows, "density_ratio")["value"]
    cases = sorted({r["case"] for r in rows if r["case"]}, key=lambda c: int(c[1:]))
    entries = [case_entry(rows, c, ga, density_ratio) for c in cases]
    lo = min(e["theta"] - e["theta_spread"] for e in entries)
    hi = max(e["theta"] + e["theta_spread"] for e in entries)
    thetas = np.linspace(0.5 * lo, 1.25 * hi, CURVE_POINTS)
    curve = [{"theta": float(t), **rung0_velocity_flux(float(t), ga, density_ratio)}
             for t in thetas]
    experiments = []
    for e in EXPERIMENTS:
        item: dict[str, Any] = {"key": e.key, "short": e.short, "citation": e.citation}
        if e.data_file:
            item.update({"data_file": f"src/bedload/data/reference/{e.data_file}",
                         "values_from": e.values_from, "Ga": ga, "density_ratio": density_ratio,
                         "D_p_mm": _value(rows, "D_p_mm")["value"], "cases": entries,
                         "curve": curve})
        else:
            item["why_none"] = e.why_none
        experiments.append(item)
    return {"format": RECORD_FORMAT, "paper": "Fry et al., Phys. Rev. Fluids 9, 024304 (2024)",
            "bed_edge_phi": BED_EDGE, "generated": time.strftime("%Y-%m-%d %H:%M:%S"),
            "wall_note": f"the median of {RUNG0_REPEATS} solves at the case's θ, load average "
                         f"{os.getloadavg()[0]:.2f} when the record was written",
            "experiments": experiments}


def record_path(docs: Path) -> Path:
    """``docs/ladder/experiments/experiments.json`` (a folder of its own: ``docs/ladder/*.json``
    are the cases' records)."""
    return docs / "ladder" / "experiments" / "experiments.json"


def write_record(record: dict[str, Any], docs: Path) -> Path:
    path = record_path(docs)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1) + "\n")
    return path


def read_record(path: Path) -> dict[str, Any]:
    """The experiments' record; ``BedloadError`` (one line) if it is not one."""
    return read_ladder_record(path, RECORD_FORMAT)
