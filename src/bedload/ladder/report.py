"""``bedload ladder --report``: docs/ladder.md and its figures from the ladder records alone.

Sources: ``docs/ladder/<case>.json`` (``bedload.ladder.pipeline.build_record``); figures
(``bedload.plots.ladder``) go to ``docs/ladder/``. Every number on the page is read from a
record; the prose holds none.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from bedload.ladder.cases import CASES, PAPER_T_END
from bedload.ladder.experiments import read_record as read_experiments_record
from bedload.ladder.experiments import record_path
from bedload.ladder.guide import build_summary, write_summary
from bedload.ladder.records import read_record
from bedload.plots.ladder import draw_ladder, draw_ladder_profiles
from bedload.plots.ladder_experiments import draw_ladder_experiments
from bedload.reporting import GENERATED, markdown_table
from bedload.reproduction.cases import repository_root

INTRO = (
    "The same Couette cell of a Table I case (Fry et al. 2024) at every rung of the fidelity "
    "ladder: rung 0, the steady 1-D continuum model (docs/continuum.md) with the "
    "paper's laws and with the reference run's own fits; rung 1, the unresolved Euler–Lagrange "
    "model (docs/unresolved.md), run and upscaled at h_g = d; the resolved IBM–DEM runs of "
    "`bedload reproduce` (docs/reproduction.md) or, for a case without one, its run in the "
    "Table I sweep (docs/sweep.md). The finest resolved run present is the "
    "reference: each rung's flux q, bed height h_bed (the flux barycentre ∫yφu_p dy/∫φu_p dy of "
    "Fig. 1(d), the same definition at every rung) and profiles φ(y), ⟨u_p⟩^p(y), ⟨u⟩^f(y) "
    "against it, beside the reference's 95 % intervals. Wall times are those measured on this "
    "project's 2-core machine, which ran several jobs at once: they give orders of magnitude, "
    "not benchmarks."
)

METHOD = [
    "How the errors are measured (`bedload.ladder.metrics`):",
    "",
    "- q: |q − q_ref|/q_ref; the reference's interval is that of the block means of its flux "
    "series (`flux_plateau`, docs/reproduction.md). Rung 1's own q has its interval the same way.",
    "- h_bed: the difference in d; the reference's interval is that of block ratios of "
    "Σ V_p y_p u_p / Σ V_p u_p over the averaged snapshots (mobile grains). The surface: the "
    "highest height where φ is half its largest value away from the walls (rung 0: on its own "
    "sharp profile), without an interval.",
    "- Profiles on the reference's heights away from the walls (its `near_wall` flag, 3 h_g): "
    "the largest and the root-mean-square difference, and the share of heights where the rung "
    "lies inside the reference's 95 % band (the upscaling's bands, docs/profiles.md, which take "
    "the snapshots as independent; the lag-1 autocorrelation of q says how far they are not). "
    "⟨u_p⟩^p is compared where the reference's φ ≥ 0.025 (Fig. 1(d) dashes it below) and the "
    "rung has grains; 'compared' is the share of those heights where it has. Rung 0 has no slip: "
    "its ⟨u_p⟩^p and ⟨u⟩^f are both its mixture velocity.",
    "- A rung-1 run shorter than the paper's 1300/Γ̇ averages over the same share of its run "
    "(decision 38).",
]

def _fmt(value: Any) -> Any:
    if value is None:
        return None
    if isinstance(value, float) and not math.isfinite(value):
        return "n/a"
    return value


def _err(errors: dict[str, Any] | None, name: str, field: str) -> Any:
    if not errors:
        return None
    return _fmt(errors.get(name, {}).get(field))


def rung_table(record: dict[str, Any]) -> str:
    """One row per rung: q, its interval, q/(V_s d), h_bed, its interval, wall time, how."""
    rows = []
    for e in record["rungs"]:
        if "q" not in e:
            rows.append((e["label"], None, None, None, None, None, None, e.get("status", "")))
            continue
        rows.append((e["label"] + (" (reference)" if e["key"] == record.get("reference") else ""),
                     _fmt(e["q"]), e.get("q_band"), _fmt(e.get("q/(V_s d)")), _fmt(e["h_bed"]),
                     e.get("h_bed_band"), _fmt(e.get("surface")), _fmt(e.get("wall_s")),
                     e.get("wall_note", "")))
    return markdown_table(["rung", "q/(Γ̇ d²)", "95 % interval", "q/(V_s d)", "h_bed (d)",
                           "95 % interval", "surface (d)", "wall (s)", "wall time is"], rows)


def error_table(record: dict[str, Any]) -> str:
    """One row per rung with errors against the reference."""
    rows = []
    for e in record["rungs"]:
        errors = e.get("errors")
        if not errors:
            continue
        inside = errors["q"].get("inside_band")
        rows.append((e["label"], _err(errors, "q", "rel_error"),
                     None if inside is None else ("yes" if inside else "no"),
                     _err(errors, "h_bed", "difference"), _err(errors, "surface", "difference"),
                     _err(errors, "phi", "max_abs"), _err(errors, "phi", "rms"),
                     _err(errors, "phi", "inside_band"),
                     _err(errors, "u_p", "max_abs"), _err(errors, "u_p", "rms"),
                     _err(errors, "u_p", "compared"),
                     _err(errors, "u_f", "max_abs"), _err(errors, "u_f", "rms"),
                     _fmt(e.get("wall_s"))))
    return markdown_table(["rung", "|Δq|/q_ref", "q inside the ref.'s interval", "Δh_bed (d)",
                           "Δsurface (d)",
                           "max |Δφ|", "rms Δφ", "share in φ band", "max |Δu_p|", "rms Δu_p",
                           "u_p compared", "max |Δu_f|", "rms Δu_f", "wall (s)"], rows)


def band_table(record: dict[str, Any]) -> str:
    """The reference's 95 % half widths: what an error must exceed to be seen."""
    ref = next(e for e in record["rungs"] if e["key"] == record["reference"])
    other = next((e for e in record["rungs"] if e.get("errors")), None)
    rows = [("q (relative)", other["errors"]["q"]["band_rel_half_width"] if other else None),
            ("h_bed (d)", None if not ref.get("h_bed_band") else
             0.5 * (ref["h_bed_band"][1] - ref["h_bed_band"][0]))]
    if other:
        rows += [(f"{name} (median over the compared heights)",
                  _fmt(other["errors"][name]["band_half_width"])) for name in ("phi", "u_p", "u_f")]
    return markdown_table(["reference's 95 % half width", "value"], rows)


def balance_table(record: dict[str, Any]) -> str:
    rows = [(e["label"], _fmt(e["max |zeta_b^{f,x}| / (rho_f g)"])) for e in record["rungs"]
            if "max |zeta_b^{f,x}| / (rho_f g)" in e]
    return markdown_table(["run", "largest |ζ_b^{f,x}|/(ρ_f g) (eq. 44), away from the walls"], rows)


def case_section(record: dict[str, Any]) -> list[str]:
    case = CASES.get(record["case"])
    lines = ["", f"## {record['title']} (`{record['case']}`)", "",
             f"Config `{record['config']}`. "]
    rung1 = next((e for e in record["rungs"] if e["key"] == "rung1"), {})
    if rung1:
        lines[-1] += (f"Rung 1 runs to t = {rung1['t_end']:g}/Γ̇ and averages "
                      f"[{rung1['window'][0]:.4g}, {rung1['window'][1]:.4g}]/Γ̇")
        lines[-1] += (f" ({rung1['samples']} snapshots)." if "samples" in rung1 else ".")
        if rung1.get("protocol_reason"):
            lines[-1] += f" {rung1['protocol_reason']}"
        rate = rung1.get("wall_s per 1/Γ̇")
        if rate is not None:
            lines[-1] += (f" Measured: {rate:.3g} s of wall time per 1/Γ̇ (initialisation "
                          f"included); the paper's {PAPER_T_END:g}/Γ̇ would take "
                          f"{rate * PAPER_T_END / 3600:.2g} h at that rate.")
    if record.get("reference") is None:
        lines += ["", "**No resolved run of this case exists**: no errors can be measured; the "
                  "rungs' values and costs are shown for when one is run (`bedload reproduce`, "
                  "after adding the case to `bedload.reproduction.cases`)."]
    else:
        ref = next(e for e in record["rungs"] if e["key"] == record["reference"])
        lines += ["", f"Reference: {ref['label']} (`{record['reference_case']}`), averaged over "
                  f"[{ref['window'][0]:.4g}, {ref['window'][1]:.4g}]/Γ̇ with {ref['samples']} "
                  f"snapshots."]
        carried = [e for e in record["rungs"] if "carried_from" in e]
        if carried:
            lines += ["", "Carried from an earlier record (the runs' profiles files were not on "
                      "this machine; their values are unchanged): "
                      + "; ".join(f"{e['label']}, {e['carried_from']}" for e in carried) + "."]
        if case is not None and len(case.resolved) > sum(e["rung"] == "resolved"
                                                          for e in record["rungs"]):
            missing = [n for n in case.resolved if n != record["reference_case"]]
            lines += ["", "Resolved runs of this case without a summary yet (left out until "
                      "`bedload reproduce` writes one, then `bedload ladder` takes the finest "
                      f"as the reference): {', '.join(f'`{n}`' for n in missing)}."]
    lines += ["", "### The rungs", "", rung_table(record), ""]
    if record.get("reference") is not None:
        lines += ["### Errors against the reference", "", error_table(record), "",
                  "Velocities in Γ̇ d. The reference's own uncertainty:", "", band_table(record), ""]
        lines += ["Closure of the fluid's x-balance in the upscaled profiles:", "",
                  balance_table(record), ""]
    lines += [f"![profiles of {record['case']}](ladder/{record['case']}_profiles.png)"]
    return lines


def record_paths(docs: Path) -> list[Path]:
    """The records of ``docs/ladder/``, in the order of ``CASES`` (others after, by name)."""
    folder = docs / "ladder"
    paths = sorted(folder.glob("*.json")) if folder.exists() else []
    order = {name: i for i, name in enumerate(CASES)}
    return sorted(paths, key=lambda p: (order.get(p.stem, len(order)), p.stem))


def write_report(docs: Path | None = None, summary_file: Path | None = None) -> Path:
    """Rebuild docs/ladder.md and the figures of docs/ladder/ from the records; its path. Given
    ``summary_file``, also write there what ``bedload info`` reads (``bedload.ladder.guide``)."""
    import matplotlib

    matplotlib.use("Agg")

    docs = docs or repository_root() / "docs"
    paths = record_paths(docs)
    records = [read_record(p) for p in paths]
    lines = ["# The fidelity ladder, measured", "",
             GENERATED.format(command="bedload ladder --report")
             + " Sources: `docs/ladder/<case>.json` (`bedload ladder CASE`).", "", INTRO, "",
             *METHOD, ""]
    if not records:
        lines += ["No ladder records yet (`bedload ladder CASE --run`)."]
    else:
        draw_ladder(paths, docs / "ladder")
        draw_ladder_profiles(paths, docs / "ladder")
        lines += ["![error against wall time](ladder/ladder.png)", ""]
        summary = []
        for r in records:
            for e in r["rungs"]:
                if "q" in e:
                    summary.append((r["case"], e["label"], _fmt(e.get("q/(V_s d)")),
                                    _err(e.get("errors"), "q", "rel_error"),
                                    _err(e.get("errors"), "phi", "rms"), _fmt(e.get("wall_s"))))
        lines += ["Every case and rung:", "",
                  markdown_table(["case", "rung", "q/(V_s d)", "|Δq|/q_ref", "rms Δφ", "wall (s)"],
                                 summary), ""]
        for r in records:
            lines += case_section(r)
    lines += experiments_section(docs)
    if summary_file is not None:
        write_summary(build_summary(records, docs), summary_file)
    path = docs / "ladder.md"
    path.write_text("\n".join(lines) + "\n")
    return path


EXPERIMENTS_MAPPING = (
    "The experiments are pressure-driven channel flows over a deep bed, rung 0 the bed of the "
    "Couette cell under a uniform shear stress; they are matched by the fluid's shear stress at "
    "the bed (decision 80, `bedload.ladder.experiments`). θ is the experiment's Shields number, "
    "the bed shear stress of the clear fluid's plane Poiseuille flow over its height h_f (Sh of "
    "Biegert et al. 2017, eq. 31), which rung 0 carries through its bed; Re_p = θ Ga², the "
    "shear rate τ_b/η_f taking the place of Γ̇; r is the experiment's density ratio; the laws are "
    "the paper's (eqs. 37, 38, β from eq. 51). The measured quantity is q_v = ∫ u_p dy, the "
    "grains' velocity profile integrated over the depth (their eq. 34), over the fluid's flow "
    "rate q_f = Re_b ν; rung 0's q_v is ∫ u dy over the heights where φ ≥ {edge:g}, the bed's "
    "top as Biegert et al. define it. Rung 0 leaves out what the channel adds: the stress grows "
    "into the bed with the pressure gradient (at a depth h below the surface by 2h/h_f of the "
    "bed's stress), the fluid flows through the bed, and the grains slip against it."
)


def experiments_section(docs: Path) -> list[str]:
    """docs/ladder.md's section on the experiments, from ``docs/ladder/experiments/`` (nothing
    but a pointer to the command when that record is not there yet)."""
    lines = ["", "## Against experiments: laminar bedload in channel flows", ""]
    path = record_path(docs)
    if not path.exists():
        return lines + ["No experiments record yet (`bedload ladder --experiments`)."]
    record = read_experiments_record(path)
    lines += [f"Source: `docs/{path.relative_to(docs).as_posix()}` (`bedload ladder "
              "--experiments`). The laminar bedload experiments Fry et al. (2024) cite, against "
              "rung 0.", "",
              EXPERIMENTS_MAPPING.format(edge=record["bed_edge_phi"]), ""]
    for experiment in record["experiments"]:
        lines += [f"### {experiment['citation']}", ""]
        if not experiment.get("cases"):
            lines += [f"No values: {experiment['why_none']}.", ""]
            continue
        lines += [f"Values: {experiment['values_from']} (`{experiment['data_file']}`, each with "
                  f"its table or equation): glass spheres of D_p = {experiment['D_p_mm']:g} mm, "
                  f"Ga = {experiment['Ga']:g} and r = {experiment['density_ratio']:g} (the "
                  "simulations' values, set to match the experiments). Measured are the printed "
                  "mean of q_v/q_f and its bounds (the mean ∓ one standard deviation); θ's ± is "
                  "the printed one, from h_f's uncertainty of a grain radius.", ""]
        rows = [(c["case"], c["Re_b"], c["h_f/D_p"], f"{c['theta']:g} ± {c['theta_spread']:g}",
                 c["rung0"]["Re_p"], c["rung0"]["beta"], c["measured"]["q_v/q_f"],
                 [c["measured"]["low"], c["measured"]["high"]], c["rung0"]["q_v/q_f"],
                 c["rung0"]["q_v/q_f at theta -+ spread"], c["rung0"]["ratio"],
                 c["rung0"]["q/q_f"], c["rung0"]["wall_s"]) for c in experiment["cases"]]
        lines += [markdown_table(["case", "Re_b", "h_f/D_p", "θ", "Re_p = θ Ga²", "β (eq. 51)",
                                  "measured q_v/q_f", "measured bounds", "rung 0 q_v/q_f",
                                  "rung 0 at θ ∓ its ±", "rung 0 / measured",
                                  "rung 0 q/q_f (∫φu dy)", "rung 0 wall (s)"], rows), ""]
        ratios = [c["rung0"]["ratio"] for c in experiment["cases"]]
        inside = [c["case"] for c in experiment["cases"]
                  if c["rung0"]["q_v/q_f at theta -+ spread"][0] <= c["measured"]["high"]]
        tail = [c["rung0"]["q_v/q_f, every height with grains"] / c["rung0"]["q_v/q_f"] - 1.0
                for c in experiment["cases"]]
        lines += [f"Rung 0 gives {min(ratios):.2g} to {max(ratios):.2g} times the measured q_v at "
                  "the printed θ. Over θ's ± its range reaches the measured bounds for "
                  + (", ".join(inside) if inside else "none of the cases") + ". Counting "
                  f"rung 0's dilute tail (φ < {record['bed_edge_phi']:g}) too would add "
                  f"{100 * min(tail):.2g} to {100 * max(tail):.2g} % to its q_v. Re_p here is "
                  "below that of the paper's cases, where eq. (51) was fitted. Rung 0's wall "
                  f"time: {record['wall_note']}.", ""]

    draw_ladder_experiments([path], docs / "ladder")
    lines += ["![rung 0 against the experiments](ladder/experiments.png)"]
    return lines
