"""``bedload reproduce --report``: docs/reproduction.md from the reproduction records and summaries.

Sources, nothing else: the records ``docs/validation/records/reproduction_<case>.json`` (paper
value, band, pass/fail) and the summaries ``docs/reproduction/<case>.json`` (every measured
number, the run's sittings and their wall times). Figures are the files of
``docs/reproduction/<case>/`` drawn by the same chain.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path
from typing import Any

from bedload.reporting import GENERATED, markdown_table
from bedload.reproduction.cases import CASES, repository_root
from bedload.validation import read_records

INTRO = (
    "The paper's reference case (Re_p = 1, θ = 0.67, r = 2.5; Fry et al. 2024, Sec. II C) run "
    "end to end by `bedload reproduce CASE`: dry settling, fixed-bed Couette flow, release, the "
    "run, upscaling at h_g = d, d/2, d/4, d/10, the fits, and each value the paper reports next "
    "to the measured one. A value outside its band is shown as a result, not hidden; the bands "
    "were fixed before the runs (docs/decisions.md, 23). A run that has not reached its "
    "protocol's window yet is averaged over what it has (the first line of each section says "
    "over which window)."
)


def _summary(docs: Path, name: str) -> dict[str, Any] | None:
    path = docs / "reproduction" / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def _fmt(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return "n/a"
    return value


def _sittings_table(sittings: list[dict[str, Any]]) -> str:
    rows = []
    for s in sittings:
        span = s["t_to"] - s["t_from"]
        rate = s["wall_s"] / span if span > 0 else math.nan
        rows.append((s["started"], "yes" if s["initialisation_included"] else "no", s["t_from"],
                     s["t_to"], s["wall_s"] / 60.0, _fmt(rate)))
    return markdown_table(["sitting started", "initialisation", "t from (1/Γ̇)", "t to (1/Γ̇)",
                           "wall (min)", "wall s per 1/Γ̇ (initialisation included)"], rows)


PAPER_PROTOCOL_END = 1300.0
"""The paper's run length in 1/Γ̇ (Sec. II C): what a segment's measured rate is scaled to."""


def _rate(sittings: list[dict[str, Any]]) -> float | None:
    """The median wall time per 1/Γ̇ of the sittings without the initialisation."""
    rates = [s["wall_s"] / (s["t_to"] - s["t_from"]) for s in sittings
             if not s["initialisation_included"] and s["t_to"] > s["t_from"]]
    return statistics.median(rates) if rates else None


def _protocol_cost(sittings: list[dict[str, Any]]) -> str | None:
    """What the paper's whole protocol would cost at the median wall rate of the sittings that
    ran without the initialisation (None when there are none)."""
    median = _rate(sittings)
    if median is None:
        return None
    return (f"At the sittings' median rate, {median:.3g} s of wall time per 1/Γ̇, the paper's "
            f"{PAPER_PROTOCOL_END:g}/Γ̇ at this resolution would take "
            f"{median * PAPER_PROTOCOL_END / 3600:.3g} h beside the fixed-bed start "
            "(`bedload info CONFIG` estimates it before a run from the shipped benchmark; "
            "docs/performance.md says what the step costs and what brings it down).")


BESIDE_QUANTITIES = ("q_mean", "beta", "phi_c", "b", "mu1", "mu2", "sqrt_k0", "phi_m")
"""The quantities with a 95 % interval that two runs of the same case are compared on."""
BESIDE_SHOWN = ("h_bed", "eta_eq_f at phi = 0.3", "eta_eq_m at phi = 0.3",
                "max granular velocity / (Gamma d)", "phi at the static-zone edge K = 1e-5")
"""Quantities without an interval, shown side by side without a verdict."""


def _interval(m: dict[str, Any], quantity: str) -> tuple[float, float] | None:
    if quantity == "q_mean":
        return m["q_ci_low"], m["q_ci_high"]
    ci = m.get(f"{quantity} ci")
    return (float(ci[0]), float(ci[1])) if ci is not None else None


def consistent(a: float, a_ci: tuple[float, float], b: float, b_ci: tuple[float, float]) -> bool:
    """Whether two estimates with 95 % intervals differ by less than their combined 95 % spread,
    |a − b| <= 1.96 sqrt(σ_a² + σ_b²), with σ the interval's half-width over 1.96 (the usual
    two-sample test at the 5 % level, the intervals taken as normal)."""
    sigma_a, sigma_b = ((hi - lo) / (2 * 1.96) for lo, hi in (a_ci, b_ci))
    return abs(a - b) <= 1.96 * math.hypot(sigma_a, sigma_b)


def beside_table(m: dict[str, Any], other: dict[str, Any]) -> str:
    """This run's measured quantities beside another run's of the same case: for each quantity
    with an interval, whether the two agree (``consistent``), and the rest shown as they are."""
    rows = []
    for quantity in BESIDE_QUANTITIES:
        mine, theirs = _interval(m, quantity), _interval(other, quantity)
        if quantity not in m or quantity not in other or mine is None or theirs is None:
            continue
        verdict = "agree" if consistent(m[quantity], mine, other[quantity], theirs) else "**differ**"
        rows.append((quantity, m[quantity], list(mine), other[quantity], list(theirs), verdict))
    rows += [(quantity, _fmt(m[quantity]), None, _fmt(other[quantity]), None, "")
             for quantity in BESIDE_SHOWN if quantity in m and quantity in other]
    return markdown_table(["quantity", "this run", "95 % interval", "the other run", "95 % interval",
                           "at the 5 % level"], rows)


def _beside_section(case_name: str, summary: dict[str, Any], docs: Path) -> list[str]:
    other_name = CASES[case_name].beside
    other = _summary(docs, other_name) if other_name else None
    if other is None:
        return []
    lines = [f"### Beside `{other_name}` (the same case, the other scheme)", "",
             f"Windows: this run [{summary['window'][0]:.4g}, {summary['window'][1]:.4g}]/Γ̇, the "
             f"other [{other['window'][0]:.4g}, {other['window'][1]:.4g}]/Γ̇. Two values agree when "
             "they differ by less than 1.96 times the root of the sum of their squared standard "
             "errors (each from its 95 % interval), fixed before the comparison.", "",
             beside_table(summary["measured"], other["measured"]), ""]
    mine, theirs = _rate(summary.get("sittings", [])), _rate(other.get("sittings", []))
    if mine and theirs:
        lines += [f"Wall time per 1/Γ̇ (median of the sittings): {mine:.3g} s here, {theirs:.3g} s "
                  f"there ({theirs / mine:.3g} times this run's; the sittings ran on a shared "
                  "machine, see their dates).", ""]
    return lines


def _case_section(name: str, summary: dict[str, Any] | None, records: list[Any],
                  docs: Path) -> list[str]:
    case = CASES[name]
    lines = ["", f"## {case.validation_name}: {case.title}", ""]
    if summary is None:
        return lines + ["Not run yet (`bedload reproduce " + name + "`)."]
    m = summary["measured"]
    w = summary["window"]
    reached = summary["t_reached"]
    lines += [
        f"Config `{summary['config']}`; run reached t = {reached:.4g}/Γ̇ of {summary['t_end']:.4g}; "
        f"averaged over [{w[0]:.4g}, {w[1]:.4g}]/Γ̇ with {m['samples']} snapshots "
        f"(the protocol's window: [{summary['protocol_window'][0]:g}, "
        f"{summary['protocol_window'][1]:g}]).",
        "",
    ]
    if reached < summary["t_end"] * (1 - 1e-9):
        lines += [f"**Interim:** the run has not reached t_end; `bedload reproduce {name}` goes on "
                  "from its last checkpoint, and the page is rebuilt at the end.", ""]
    if summary.get("sittings"):
        lines += ["Cost of the run, per sitting:", "", _sittings_table(summary["sittings"]), ""]
        cost = _protocol_cost(summary["sittings"])
        if cost is not None:
            lines += [cost, ""]
    if summary.get("config_changes"):
        lines += ["Config changes made on resume (recorded in the run file):", "",
                  markdown_table(["from t (1/Γ̇)", "key", "was", "became"],
                                 [(c["time"], c["key"], c["old"], c["new"])
                                  for c in summary["config_changes"]]), ""]
    lines += [
        "### Compared with the paper",
        "",
        markdown_table(
            ["quantity", "measured", "95 % interval", "paper", "band", "result", "source"],
            [(r.quantity, _fmt(r.value), m.get(f"{r.quantity} ci"), r.reference,
              f"{r.kind} {r.tolerance:g}", "pass" if r.passed else "**outside**",
              r.reference_source) for r in records]),
        "",
    ]
    outside = [(r.quantity, case.readings[r.quantity]) for r in records
               if not r.passed and r.quantity in case.readings]
    if outside:
        lines += ["Outside its band, and what explains it:", ""]
        lines += [f"- **{quantity}**: {reading}" for quantity, reading in outside]
        lines.append("")
    lines += [
        "### Shown beside the paper (no band)",
        "",
    ]
    banded = {r.quantity for r in records}
    rows = [(pv["quantity"], _fmt(m.get(pv["quantity"], math.nan)), m.get(f"{pv['quantity']} ci"),
             pv["value"], pv["source"]) for pv in summary["paper_values"]
            if pv["quantity"] not in banded]
    lines += [markdown_table(["quantity", "measured", "95 % interval", "paper", "source"], rows), ""]
    q = [("q/(V_s d) over the window", m["q_mean/(V_s d)"]),
         ("q/(Γ̇ d²), mean", m["q_mean"]), ("95 % interval (block means)",
                                              [m["q_ci_low"], m["q_ci_high"]]),
         ("q_conv plateau (eq. 8) from t =", m["plateau_start"]),
         ("lag-1 autocorrelation of the sampled q", m["q_lag1_autocorrelation"]),
         ("bed height h_bed (d)", m["h_bed"]),
         ("drag / Richardson–Zaki (median, moving layer)",
          _fmt(m["drag / Richardson-Zaki (median over the moving layer)"]))]
    q += [(key, _fmt(value)) for key, value in m.items() if key.startswith("max |zeta")]
    q += [(f"max granular velocity at h_g = {hg} d", _fmt(v))
          for hg, v in m["max granular velocity by h_g"].items()]
    q += [(f"drag / Richardson–Zaki at h_g = {hg} d", _fmt(v))
          for hg, v in m.get("drag / Richardson-Zaki by h_g", {}).items()]
    lines += ["### Other measurements", "", markdown_table(["quantity", "value"], q), ""]
    lines += _beside_section(name, summary, docs)
    rung0 = m.get("rung 0", {})
    if rung0:
        rows = [(name, _fmt(r.get("q/(V_s d)", math.nan)), _fmt(r.get("bed surface", math.nan)),
                 _fmt(r.get("max |phi - phi_run|", math.nan)),
                 _fmt(r.get("max |u - u_run| / lid", math.nan)), _fmt(r.get("wall_s", math.nan)),
                 r.get("error", ""))
                for name, r in rung0.items()]
        rows.append(("this run (h_g = d)", m["q_mean/(V_s d)"], m["h_bed"], 0.0, 0.0, None, ""))
        lines += ["### Rung 0 beside the run (docs/continuum.md)", "",
                  "The steady 1-D continuum model of the same cell, with the paper's laws and "
                  "with this run's own fits; its profiles against the run's away from the walls.",
                  "", markdown_table(["laws", "q/(V_s d)", "bed surface (d)", "largest Δφ",
                                      "largest Δu / lid speed", "wall (s)", "problem"], rows), ""]
    errors = [f"- {k}: {v}" for k, v in m.items() if k.endswith(" error")]
    if errors:
        lines += ["Fits that failed:", "", *errors, ""]
    figures = sorted((docs / "reproduction" / name).glob("*.png"))
    if figures:
        lines += ["### Figures (the paper's layout; `bedload plot`)", ""]
        lines += [f"![{f.stem}](reproduction/{name}/{f.name})" for f in figures]
    return lines


def write_report(docs: Path | None = None) -> Path:
    """Rebuild docs/reproduction.md; returns its path."""
    docs = docs or repository_root() / "docs"
    records_dir = docs / "validation" / "records"
    records = read_records(records_dir) if records_dir.exists() else []
    lines = ["# Reproduction of the paper", "",
             GENERATED.format(command="bedload reproduce --report")
             + " Sources: `docs/validation/records/reproduction_<case>.json` and "
             "`docs/reproduction/<case>.json`.", "", INTRO]
    for name, case in CASES.items():
        mine = [r for r in records if r.case == case.validation_name and r.form == "full"]
        lines += _case_section(name, _summary(docs, name), mine, docs)
    path = docs / "reproduction.md"
    path.write_text("\n".join(lines) + "\n")
    return path
