"""Diagnostic rung-1 runs of a ladder case (docs/ladder.md, "Why rung 1's flux is low").

    PYTHONPATH=src python scripts/rung1_diagnostic.py CASE VARIANT [--runs DIR] [--t-end T]

VARIANT:

- ``kernel0``: the package's rung 1 with ``[unresolved] kernel_width = 0`` (each grain's weights
  are its exact sphere–slab shares, variance d²/20, instead of those smoothed by eq. (11));
- ``grain_exchange``: the package's rung 1 with the column's drag sink replaced by the exact
  reaction of the grains' forces, −Σ_p W_jp f_p/(A Δy) with f_p = c_p (Σ_k W_kp u_k − u_p),
  solved implicitly (a dense solve per step). NOT the package's model: the package's column
  takes Σ_p W_jp c_p (u_j − u_p), the cell's own velocity (``bedload.unresolved.model``).

The run goes to ``<runs>/<CASE>_rung1_<VARIANT>.h5`` through
``bedload.reproduction.pipeline.run_case`` (sittings file with its wall time), where
``bedload ladder CASE`` finds it (``LadderCase.diagnostics``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from bedload.ladder.cases import CASES
from bedload.ladder.pipeline import rung1_config
from bedload.progress import configure_cli_logging
from bedload.reproduction.pipeline import Paths, run_case
from bedload.unresolved import model as unresolved_model
from bedload.unresolved.column import SOLVED


def grain_exchange_step(self: unresolved_model.UnresolvedModel, dt: float) -> None:
    """``UnresolvedModel.time_step`` with the fluid's sink the exact reaction of f_p."""
    p = self.dem.particles
    phi, c = self.coupling()
    velocity = p.velocity.copy()
    fluid = self.fluid
    n, dy, eta = fluid.cells, fluid.dy, fluid.viscosity
    weights = self.projection.gather(np.eye(n))               # (N, cells): W_jp
    spread = weights.T / (self.projection.area * dy)          # (cells, N): W_jp / (A Δy)
    inertia = fluid.density * (1.0 - phi) * dy / dt
    inner, wall = eta / dy, 2.0 * eta / dy
    matrix = np.diag(inertia + 2.0 * inner)
    matrix[0, 0] += wall - inner
    matrix[-1, -1] += wall - inner
    k = np.arange(n - 1)
    matrix[k, k + 1] -= inner
    matrix[k + 1, k] -= inner
    matrix += dy * (spread * c[None, :]) @ weights
    rhs = np.empty((n, len(SOLVED)))
    for j, component in enumerate(SOLVED):
        rhs[:, j] = inertia * fluid.velocity[component] + dy * spread @ (c * velocity[:, component])
        rhs[-1, j] += wall * fluid.top_velocity[component]
    solution = np.linalg.solve(matrix, rhs)
    for j, component in enumerate(SOLVED):
        fluid.velocity[component] = solution[:, j]
    fluid.time += dt
    fluid.iteration += 1
    self.force = c[:, None] * (self.projection.gather(fluid.velocity.T) - velocity)
    if self.grains_held:
        self.dem.time = self.dem.time + dt
    else:
        self.dem.advance(dt, self.force)
        self._placed = None
    self.last_dt = dt
    self.time, self.iteration = fluid.time, fluid.iteration


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("case", choices=sorted(CASES))
    parser.add_argument("variant", choices=("kernel0", "grain_exchange"))
    parser.add_argument("--runs", default="runs/ladder", type=Path)
    parser.add_argument("--t-end", type=float, default=None,
                        help="run length in 1/Γ̇ (default: the case's diagnostic length)")
    args = parser.parse_args()
    configure_cli_logging(sys.stderr)
    case = CASES[args.case]
    spec = next((d for d in case.diagnostics if d.variant == args.variant), None)
    t_end = args.t_end or (spec.t_end if spec else 30.0)
    name = f"{case.rung1_name}_{args.variant}"
    paths = Paths(args.runs, name)
    config = rung1_config(case, args.runs)
    changes = {"run": {"t_end": t_end, "output": str(paths.run)}}
    if args.variant == "kernel0":
        changes["unresolved"] = {"kernel_width": 0.0}
    else:
        unresolved_model.UnresolvedModel.time_step = grain_exchange_step
    run_case(config.replace(**changes), paths)
    return 0


if __name__ == "__main__":
    sys.exit(main())
