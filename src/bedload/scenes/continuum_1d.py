"""Scene kind ``continuum_1d``: rung 0 of the fidelity ladder, the steady 1-D mixture model.

The same ``[physics]``/``[dimensional]``, ``[geometry]`` and ``[particles]`` keys as the
``bedload_couette`` scene describe the cell; ``[rheology]`` gives the laws (the paper's values
unless set; β from eq. 51 unless set). ``bedload run`` solves it (``bedload.continuum``) in a
fraction of a second and writes a profiles file (the layout of ``bedload upscale``, so that
``bedload plot`` and ``bedload fit`` read it) with φ, u, γ̇, P^p, K, μ and η_eq^f over y and the
flux q = ∫ φ u dy as the attribute ``q_mean``. Units: d, 1/Γ̇, ρ_f.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bedload import scaling
from bedload.continuum import Cell, MixtureLaws, solve
from bedload.errors import BedloadError, ConfigError
from bedload.rheology import laws
from bedload.scenes import SceneKind, register_kind
from bedload.scenes.bedload_couette import (
    DIMENSIONAL,
    GEOMETRY,
    PARTICLES,
    PHYSICS,
    dimensionless,
    fluid_thickness,
)
from bedload.schema import Key, Section
from bedload.upscaling.profiles_file import write_profiles

if TYPE_CHECKING:
    from bedload.config import Config
    from bedload.continuum import Solution

LOGGER = logging.getLogger(__name__)

RUN = Section(
    "run",
    (Key("output", str, "runs/continuum.h5", "", "profiles file (HDF5) to write"),),
    doc="Where the profiles go.",
)

RHEOLOGY = Section(
    "rheology",
    (
        Key("beta", float, None, "", "β of the fluid-phase law (1 − φ)^−β (eq. 32); unset: eq. (51)",
            low=0),
        Key("phi_c", float, laws.PAPER["phi_c"], "", "φ_c of eq. (37)", low=0, open_low=True,
            high=1, open_high=True),
        Key("b", float, laws.PAPER["b"], "", "b of eq. (37)", low=0),
        Key("mu1", float, laws.PAPER["mu1"], "", "μ₁ of eq. (38)", low=0),
        Key("mu2", float, laws.PAPER["mu2"], "", "μ₂ of eq. (38)", low=0),
        Key("sqrt_k0", float, laws.PAPER["sqrt_k0"], "", "√K₀ of eq. (38)", low=0, open_low=True),
        Key("alpha", float, laws.PAPER["alpha"], "", "α of K = J + α I² (eq. 36)", low=0),
    ),
    doc="The upscaled laws (Sec. IV B); defaults: the paper's all-case values.",
)


def cell_and_laws(config: Config) -> tuple[Any, Any]:
    """The ``Cell`` and ``MixtureLaws`` of a config (units d, 1/Γ̇, ρ_f); a config without
    ``[rheology]`` (a ``bedload_couette`` one) gets the section's defaults."""
    if config["geometry"]["slope_deg"] != 0.0:
        raise ConfigError(f"geometry.slope_deg = {config['geometry']['slope_deg']:g}: rung 0 "
                          "models a horizontal bed (slope_deg = 0)")
    numbers, _ = dimensionless(config)
    box = config["geometry"]["box"]
    particles = config["particles"]
    grains = particles["count"] * math.pi / 6.0 * scaling.mean_cube_uniform(particles["dispersion"])
    rheology = (config["rheology"] if "rheology" in config.sections
                else {key.name: key.default for key in RHEOLOGY.keys})
    beta = rheology["beta"]
    if beta is None:
        beta = float(laws.beta_from_re_theta(numbers.reynolds, numbers.shields,
                                             numbers.density_ratio))
    cell = Cell(eta_f=numbers.viscosity,
                buoyant_weight=(numbers.density_ratio - 1.0) * numbers.gravity,
                rho_p=numbers.density_ratio, height=box[1],
                lid_speed=scaling.top_wall_speed(1.0, fluid_thickness(config)),
                grain_height=grains / (box[0] * box[2]))
    law = MixtureLaws(beta=beta, **{k: rheology[k] for k in
                                    ("phi_c", "b", "mu1", "mu2", "sqrt_k0", "alpha")})
    return cell, law


def check(config: Config) -> None:
    """The cell's physics is given one way, and the grains fit below the lid."""
    given = {name: [k for k, v in config[name].items() if v is not None]
             for name in ("physics", "dimensional")}
    if given["physics"] and given["dimensional"]:
        raise ConfigError(f"physics.{given['physics'][0]} and dimensional."
                          f"{given['dimensional'][0]} are both set: give one of [physics], "
                          "[dimensional]")
    cell, law = cell_and_laws(config)
    if cell.grain_height / law.phi_c >= cell.height:
        raise ConfigError(f"particles.count = {config['particles']['count']}: packed at φ_c the "
                          f"grains are {cell.grain_height / law.phi_c:.3g} d thick, not below the "
                          f"lid at L_y = {cell.height:g} d")


def derive(config: Config) -> dict[str, float]:
    cell, law = cell_and_laws(config)
    return {"beta": law.beta, "lid_speed": cell.lid_speed, "grain_height": cell.grain_height,
            "eta_f": cell.eta_f, "buoyant_weight": cell.buoyant_weight}


DERIVED_DOC = {
    "beta": "β: exponent of the fluid-phase law used",
    "lid_speed": "U_top/(Γ̇d): lid speed Γ̇ h_f",
    "grain_height": "h_p/d: grain volume per unit area of the bed",
    "eta_f": "η_f/(ρ_f Γ̇ d²): fluid viscosity",
    "buoyant_weight": "(ρ_p − ρ_f) g/(ρ_f Γ̇² /d): buoyant weight per unit volume of grains",
}


def profiles_dataset(solution: Solution, config: Config) -> Any:
    """The solution in the profiles-file layout of ``bedload upscale`` (docs/profiles.md)."""
    import xarray as xr

    numbers, _ = dimensionless(config)
    s = solution
    moving_or_fluid = (s.gamma_dot > 0.0) | (s.phi == 0.0)
    grains = s.phi > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        eta_m = np.where(s.gamma_dot > 0.0, s.tau / s.gamma_dot, np.nan)  # τ/γ̇ (eq. 54)
        j = np.where(grains, numbers.viscosity * s.gamma_dot / s.pressure, np.nan)
        f = np.where(grains, s.pressure / (numbers.viscosity * s.gamma_dot), np.nan)
    data = {
        "phi": s.phi, "u_f": s.u, "u_p": np.where(s.phi > 0.0, s.u, np.nan), "u_vol": s.u,
        "gamma_dot": s.gamma_dot, "gamma_dot_p": s.gamma_dot, "P_p": s.pressure,
        "K": s.k, "J": j, "F": f, "mu_eq_p": np.where(grains, s.mu, np.nan),
        "eta_eq_f": s.eta_eq_f, "eta_eq_m": eta_m,
        "static": ~moving_or_fluid, "near_wall": np.zeros_like(s.phi, dtype=bool),
    }
    attrs = {"Re_p": numbers.reynolds, "theta": numbers.shields,
             "density_ratio": numbers.density_ratio, "eta_f": numbers.viscosity, "rho_f": 1.0,
             "d": 1.0, "g": np.array([0.0, -numbers.gravity, 0.0]),
             "box": np.asarray(config["geometry"]["box"], dtype=float), "hg": 0.0,
             "samples": 0, "h_bed": s.bed_surface, "h_bed_method": "continuum surface",
             "q_mean": s.flux, "tau": s.tau, "source_run": "continuum_1d",
             "model": "continuum_1d (bedload.continuum, rung 0)"}
    return xr.Dataset({k: ("y", np.asarray(v)) for k, v in data.items()},
                      coords={"y": ("y", s.y, {"units": "d"})}, attrs=attrs)


def rung0_line(config: Config) -> str:
    """What rung 0 says about a config of the same cell (``bedload info`` of a resolved scene)."""
    import time

    try:
        cell, law = cell_and_laws(config)
        clock = time.perf_counter()
        solution = solve(cell, law)
    except (BedloadError, ValueError, ArithmeticError) as exc:
        return f"rung 0 (continuum_1d): no solution for this cell ({exc})"
    numbers, _ = dimensionless(config)
    return (f"rung 0 (continuum_1d, the paper's laws, docs/continuum.md): q/(V_s d) = "
            f"{solution.flux / numbers.settling_velocity:.3g}, bed surface "
            f"{solution.bed_surface:.3g} d, in {1e3 * (time.perf_counter() - clock):.0f} ms")


class ContinuumRun:
    """What ``bedload run`` runs for this kind: solve, write the profiles file, log q."""

    def __init__(self, config: Config):
        self.config = config
        self.solution: Solution | None = None
        # the attributes `bedload run` sets on every runnable (there are no checkpoints here)
        self.checkpoint_metadata: dict[str, Any] = {}
        self.config_changes: list[dict[str, Any]] = []

    def run(self, resume: Any = None) -> None:
        import time

        if resume is not None:
            raise ConfigError("a continuum_1d solve has nothing to resume (--resume)")
        cell, law = cell_and_laws(self.config)
        clock = time.perf_counter()
        self.solution = solve(cell, law)
        wall = time.perf_counter() - clock
        output = Path(self.config["run"]["output"])
        ds = profiles_dataset(self.solution, self.config)
        ds.attrs["wall_s"] = wall
        write_profiles(ds, output)
        numbers, _ = dimensionless(self.config)
        v_s = numbers.settling_velocity
        LOGGER.info(f"continuum_1d: q = {self.solution.flux:.4g} Γ̇d² (q/(V_s d) = "
                    f"{self.solution.flux / v_s:.4g}), bed surface {self.solution.bed_surface:.4g} d, "
                    f"clear-fluid shear rate {self.solution.tau / cell.eta_f:.4g} Γ̇, solved in "
                    f"{1e3 * wall:.3g} ms; wrote {output}")


KIND = register_kind(
    SceneKind(
        name="continuum_1d",
        doc="steady 1-D continuum mixture model of the sheared bed (rung 0; the paper's laws, "
        "Sec. IV B); units d, 1/Γ̇, ρ_f",
        sections=(RUN, PHYSICS, DIMENSIONAL, GEOMETRY, PARTICLES, RHEOLOGY),
        build=ContinuumRun,
        check=check,
        derive=derive,
        derived_doc=DERIVED_DOC,
    )
)
