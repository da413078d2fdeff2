"""Figure families of the fidelity ladder, drawn from ladder records (``bedload ladder``).

* ``ladder``           error against wall time, one point per rung and case: (a) |Δq|/q_ref with
  the reference's 95 % half width of q dashed, (b) the root-mean-square Δφ and (c) the
  root-mean-square Δ⟨u_p⟩^p over the reference's heights (``bedload.ladder.metrics``); (d) the
  flux q/(V_s d) against wall time for every rung of every case, those without a resolved
  reference included; the reference's own wall time is a dotted vertical line;
* ``ladder-profiles``  per case, φ, ⟨u_p⟩^p and ⟨u⟩^f of every rung over y, the reference's
  95 % band shaded (Fig. 1(d)'s quantities).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bedload.ladder.records import read_record
from bedload.plots import figure_family

MARKERS = {"rung0_paper": "v", "rung0_fits": "^", "rung1": "s", "dx5": "o", "dx10": "D"}
"""Marker by rung (``key`` of a record entry); the colour gives the case."""

LINES = {"rung0_paper": ":", "rung0_fits": "-.", "rung1": "--", "dx5": "-", "dx10": "-"}


def _records(paths: Sequence[Path]) -> list[dict[str, Any]]:
    return [read_record(Path(p)) for p in paths]


def chart_points(record: dict[str, Any]) -> list[dict[str, Any]]:
    """One point per rung of ``record`` that has a wall time and a flux: its wall time, q/(V_s d)
    and, where the record has a reference, |Δq|/q_ref and the rms Δφ and Δu_p (None otherwise)."""
    points = []
    for entry in record["rungs"]:
        if entry.get("wall_s") is None or entry.get("q") is None:
            continue
        errors = entry.get("errors") or {}
        points.append({
            "key": entry["key"], "label": entry["label"], "wall_s": float(entry["wall_s"]),
            "q/(V_s d)": entry.get("q/(V_s d)"),
            "q": errors.get("q", {}).get("rel_error"),
            "phi": errors.get("phi", {}).get("rms"),
            "u_p": errors.get("u_p", {}).get("rms"),
            "reference": entry["key"] == record.get("reference"),
        })
    return points


@figure_family("ladder", help="the ladder's error against wall time, one point per rung and case")
def draw_ladder(paths: Sequence[Path], output: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    records = _records(paths)
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    labelled: set[str] = set()
    for i, record in enumerate(records):
        colour = colours[i % len(colours)]
        points = chart_points(record)
        for panel, name in zip(axes[:3], ("q", "phi", "u_p"), strict=True):
            for p in points:
                if p[name] is not None and p[name] > 0:
                    panel.loglog(p["wall_s"], p[name], MARKERS.get(p["key"], "x"), color=colour)
        reference = next((e for e in record["rungs"] if e["key"] == record.get("reference")), None)
        if reference is not None:
            for panel in axes[:3]:  # the reference itself: its cost, as a vertical line
                panel.axvline(reference["wall_s"], color=colour, ls=":", lw=1)
            if reference.get("q_band"):
                low, high = reference["q_band"]
                axes[0].axhline(0.5 * (high - low) / abs(reference["q"]), color=colour, ls="--",
                                lw=1)
        for p in points:
            label = None
            if p["key"] not in labelled:
                label, _ = p["label"], labelled.add(p["key"])
            axes[3].loglog(p["wall_s"], p["q/(V_s d)"], MARKERS.get(p["key"], "x"), color=colour,
                           label=label, mfc="none" if record.get("reference") is None else colour)
        axes[3].plot([], [], "-", color=colour, label=record["title"])
    titles = ("(a) |q − q_ref| / q_ref (dashed: the reference's 95 % half width)",
              "(b) rms Δφ over the reference's heights", "(c) rms Δ⟨u_p⟩^p / (Γ̇ d), φ_ref ≥ 0.025",
              "(d) q/(V_s d), every case (open: no resolved run)")
    for ax, title in zip(axes, titles, strict=True):
        ax.set_title(title, fontsize=8)
        ax.set_xlabel("wall time of one run (s)")
        ax.grid(True, which="both", alpha=0.2)
    axes[0].set_ylabel("error against the finest resolved run")
    axes[3].legend(fontsize=6, loc="best")
    fig.suptitle("the fidelity ladder: error against cost; markers: rung "
                 "(▽ ▲ rung 0, ■ rung 1, ● ◆ resolved d/Δx = 5, 10), colours: case; dotted: the "
                 "reference's wall time", fontsize=9)
    fig.tight_layout()
    output.mkdir(parents=True, exist_ok=True)
    path = output / "ladder.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


@figure_family("ladder-profiles", help="per ladder record: phi, u_p, u_f of every rung over y")
def draw_ladder_profiles(paths: Sequence[Path], output: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    written = []
    for record in _records(paths):
        y = np.array([np.nan if v is None else v for v in record["y"]])
        fig, axes = plt.subplots(1, 3, figsize=(11, 4.5), sharey=True)
        for entry in record["rungs"]:
            profiles = entry.get("profiles")
            if not profiles:
                continue
            for ax, name in zip(axes, ("phi", "u_p", "u_f"), strict=True):
                values = np.array([np.nan if v is None else v for v in profiles[name]])
                ax.plot(values, y, LINES.get(entry["key"], "-"), label=entry["label"],
                        lw=2.0 if entry["key"] == record.get("reference") else 1.2)
                lo, hi = profiles.get(f"{name}_lo"), profiles.get(f"{name}_hi")
                if entry["key"] == record.get("reference") and lo and hi:
                    ax.fill_betweenx(y, [np.nan if v is None else v for v in lo],
                                     [np.nan if v is None else v for v in hi], alpha=0.3, lw=0)
        for ax, label in zip(axes, (r"$\phi$", r"$\langle u_{px}\rangle^p / \dot\Gamma d$",
                                    r"$\langle u_x\rangle^f / \dot\Gamma d$"), strict=True):
            ax.set_xlabel(label)
        axes[0].set_ylabel("y / d")
        axes[0].legend(fontsize=7, loc="best")
        fig.suptitle(f"{record['title']}: the rungs' profiles (h_g = d where upscaled)", fontsize=9)
        fig.tight_layout()
        output.mkdir(parents=True, exist_ok=True)
        path = output / f"{record['case']}_profiles.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
