"""Figure family ``ladder-experiments``: rung 0 against the laminar bedload experiments, drawn from
the experiments' record (``bedload ladder --experiments``, ``bedload.ladder.experiments``).

The grains' velocity integrated over the depth, q_v = ∫ u_p dy, in units of the fluid's kinematic
viscosity ν, against the Shields number: each experiment's cases as points (q_v/q_f times
Re_b = q_f/ν, with the printed bounds of q_v/q_f and the ± of θ as bars) and rung 0's q_v/ν as a
curve at the experiment's Galileo number and density ratio (with these fixed it depends on θ
alone).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from bedload.ladder.experiments import read_record
from bedload.plots import figure_family


@figure_family("ladder-experiments",
               help="rung 0's q_v against the Shields number beside the experiments' values")
def draw_ladder_experiments(paths: Sequence[Path], output: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for path in paths:
        for experiment in read_record(Path(path))["experiments"]:
            if not experiment.get("cases"):
                continue
            curve = experiment["curve"]
            line, = ax.plot([c["theta"] for c in curve], [c["q_v/nu"] for c in curve], "-",
                            label=f"rung 0, the paper's laws (Ga = {experiment['Ga']:g}, "
                                  f"r = {experiment['density_ratio']:g})")
            for case in experiment["cases"]:
                m, re_b = case["measured"], case["Re_b"]
                y = m["q_v/q_f"] * re_b
                ax.errorbar(case["theta"], y, xerr=case["theta_spread"],
                            yerr=[[y - m["low"] * re_b], [m["high"] * re_b - y]], fmt="o",
                            color="k", capsize=3)
                ax.annotate(case["case"], (case["theta"], y), textcoords="offset points",
                            xytext=(5, -12), fontsize=8)
            ax.plot([], [], "ok", label=f"{experiment['short']}, steady cases")
            line.set_zorder(1)
    ax.set_yscale("log")
    ax.set_xlabel(r"Shields number $\theta$ (the clear fluid's stress at the bed)")
    ax.set_ylabel(r"$q_v / \nu = \int u_p\,dy\,/\,\nu$")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    output.mkdir(parents=True, exist_ok=True)
    path = output / "experiments.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]
