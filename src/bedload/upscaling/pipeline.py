"""``upscale``: run file → mesoscale profiles (the steps of Sec. III and IV A, in order).

1. choose h_g, the output heights and the snapshots of the window (``timestats``);
2. per snapshot, the kernel sums of grains and fluid (``averages.snapshot_sums``);
3. time-average the sums; build from them phase averages, stresses (``stresses``), balances
   (``balances``) and rheology inputs (``rheology_inputs``) — ``derive``;
4. the same ``derive`` per sample gives the 95 % bands (``timestats.confidence_band``);
5. assemble the dataset, write the profiles file (``profiles_file``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import xarray as xr

from bedload.errors import BedloadError
from bedload.progress import Progress
from bedload.upscaling import timestats
from bedload.upscaling.averages import (
    bed_height,
    granular_flux,
    mixture_velocity,
    number_floor,
    phase_average,
    snapshot_sums,
    volume_velocity,
)
from bedload.upscaling.balances import momentum_balances, near_wall_mask
from bedload.upscaling.profiles_file import write_profiles
from bedload.upscaling.rheology_inputs import rheology_inputs, static_mask
from bedload.upscaling.source import RunSource, open_source
from bedload.upscaling.stresses import (
    COMPONENTS,
    fluid_stress_parts,
    hydrodynamic_forces,
    particle_stress_parts,
)
from bedload.upscaling.variables import VARIABLES

#: variables given 95 % bands ``<name>_lo`` / ``<name>_hi``
BAND_VARIABLES = (
    "phi", "n", "u_f", "u_p", "u_vol", "gamma_dot", "gamma_dot_p", "P_p", "Sigma_p_xy",
    "Sigma_p_yy", "Sigma_f_xy", "Sigma_f_yy", "I", "J", "K", "eta_eq_f", "mu_eq_p", "eta_eq_m",
    "mu_eq_m", "F",
)
#: a bed whose granular velocity stays below this fraction of √(|g| d) is at rest (h_bed)
AT_REST_FRACTION = 1e-3
_FLUID_SHAPES = {"eps_ibm": (), "eps_u": (3,), "eps_upup": (3, 3), "eps_p": (),
                 "eps_tau": (3, 3), "f_conv": (3,)}


def output_heights(src: RunSource, hg: float) -> np.ndarray:
    """Cell-centre heights of the run (of d/10 cells without a fluid grid; of cells of the
    smallest height of a grid stretched in y, throughout), refined so that the spacing is at
    most h_g/4."""
    dy = src.min_dy
    refine = max(1, math.ceil(4.0 * dy / hg - 1e-9))
    m = max(1, round(src.box[1] / dy)) * refine
    return (np.arange(m) + 0.5) * (src.box[1] / m)


def default_window(src: RunSource) -> tuple[float, float]:
    t_max = float(src.times.max())
    if t_max <= timestats.PAPER_T0:
        raise BedloadError(
            f"{src.path}: the run ends at t = {t_max:g}, before the paper's averaging window "
            f"[{timestats.PAPER_T0:g}, t_max]; choose one with --window T0 T1"
        )
    return timestats.PAPER_T0, t_max


def derive(sums: dict[str, np.ndarray], y: np.ndarray, src: RunSource,
           near_wall: np.ndarray) -> dict[str, np.ndarray]:
    """Every profile from (time-averaged or per-sample) kernel sums; leading axes are kept."""
    floor = number_floor(src)
    rho_f, rho_p = src.rho_f, src.rho_p
    phi = sums["phi"]
    u_p = phase_average(sums["n_u"], sums["n"], floor)
    u_f = phase_average(sums["eps_u"], sums["eps_ibm"], 1e-12)
    sf = fluid_stress_parts(sums, rho_f)
    sp = particle_stress_parts(sums, rho_p, floor)
    forces = hydrodynamic_forces(sums, sf["total"], y)
    u_vol = volume_velocity(phi, u_p[..., 0], sums["eps_u"][..., 0])
    out: dict[str, np.ndarray] = {
        "phi": phi, "eps": 1.0 - phi, "eps_ibm": sums["eps_ibm"], "n": sums["n"],
        "u_f": u_f[..., 0], "u_f_y": u_f[..., 1], "u_p": u_p[..., 0], "u_p_y": u_p[..., 1],
        "u_vol": u_vol,
        "u_mix": mixture_velocity(phi, u_p[..., 0], 1.0 - phi, u_f[..., 0], rho_p, rho_f),
        "slip": u_f[..., 0] - u_p[..., 0],
    }
    for c, (i, j) in COMPONENTS.items():
        out[f"Sigma_f_{c}"] = sf["total"][..., i, j]
        for part in ("pressure", "viscous", "stresslet", "reynolds"):
            out[f"Sigma_f_{c}_{part}"] = sf[part][..., i, j]
        out[f"Sigma_p_{c}"] = sp["total"][..., i, j]
        for part in ("contact", "kinetic", "contact_line"):
            out[f"Sigma_p_{c}_{part}"] = sp[part][..., i, j]
        out[f"Sigma_tot_{c}"] = sf["total"][..., i, j] + sp["total"][..., i, j]
    for k, name in enumerate("xy"):
        out[f"nfh_{name}"] = forces["n_fh"][..., k]
        out[f"buoyancy_{name}"] = forces["buoyancy"][..., k]
        out[f"nf1_{name}"] = forces["n_f1"][..., k]
    sigma_p_line = sp["contact_line"] + sp["kinetic"]
    out.update(momentum_balances(y, phi, sf["total"], sp["total"], forces, sums["f_conv"],
                                 sums["p_conv"], rho_f, rho_p, src.g, near_wall, sigma_p_line,
                                 sums["n_vol"]))
    out.update(rheology_inputs(y, phi, u_vol, u_f[..., 0], u_p[..., 0], sf["total"],
                               sp["total"], src.d, rho_f, rho_p, src.eta_f))
    return out


def _collect(src: RunSource, indices: np.ndarray, y: np.ndarray, hg: float
             ) -> tuple[dict[str, np.ndarray], np.ndarray, float]:
    """Kernel sums of the sampled snapshots (stacked), their fluxes, and the top of the wall."""
    per: dict[str, list[np.ndarray]] = {}
    flux = np.empty(len(indices))
    floor = 0.0
    planes_matrix = None if src.y_planes is None else src.plane_weights(y, hg)
    progress = Progress(f"upscale (h_g = {hg:g})", 0, len(indices), unit="snapshot",
                        label="snapshots done")
    with src.reader() as read:
        for s, k in enumerate(indices):
            progress.update(s)
            snap = read(int(k))
            fixed = ~src.mobile
            if fixed.any():
                tops = snap.particles["position"][fixed, 1] + 0.5 * src.diameter[fixed]
                floor = max(floor, float(tops.max()))
            flux[s] = granular_flux(src, snap)
            for key, value in snapshot_sums(src, snap, y, hg, planes_matrix).items():
                per.setdefault(key, []).append(value)
    stacked = {k: np.stack(v) for k, v in per.items()}
    for key, shape in _FLUID_SHAPES.items():
        stacked.setdefault(key, np.full((len(indices), len(y)) + shape, np.nan))
    return stacked, flux, floor


def upscale(
    path: str | Path,
    hg: float | None = 1.0,
    window: tuple[float, float] | None = None,
    samples: int | None = None,
    output: str | Path | None = None,
) -> xr.Dataset:
    """Coarse-grain the run file ``path`` into mesoscale profiles (an ``xarray.Dataset``).

    hg: h_g of eq. (11) in run length units (None: the mean diameter d); at least the grid
    spacing Δy. window: (t0, t1); default the paper's [550, t_max] with 150 samples.
    samples: how many snapshots of the window to average (default: all, or 150 for the paper's
    window). output: also write the profiles file there (HDF5, see docs/profiles.md).
    """
    src = open_source(path)
    if hg is None and not math.isfinite(src.d):
        raise BedloadError(f"{src.path}: the run has no grain diameter d; give h_g (--hg)")
    hg = src.d if hg is None else float(hg)
    dy = src.min_dy
    if not hg > 0:
        raise BedloadError(f"h_g must be positive, got {hg:g}")
    if src.has_grid and hg < dy * (1 - 1e-9):
        raise BedloadError(f"h_g = {hg:g} is below the grid spacing Δy = {dy:g} of the run")
    if window is None:
        window = default_window(src)
        if samples is None:
            samples = min(timestats.PAPER_SAMPLES, int(((src.times >= window[0])).sum()))
    t0, t1 = float(window[0]), float(window[1])
    indices = timestats.select_samples(src.times, t0, t1, samples)
    y = output_heights(src, hg)
    per_sample, flux, floor = _collect(src, indices, y, hg)
    near_wall = near_wall_mask(y, hg, src.box[1], floor)
    mean = {k: v.mean(axis=0) for k, v in per_sample.items()}
    central = derive(mean, y, src, near_wall)
    with np.errstate(invalid="ignore", divide="ignore"):
        samples_derived = derive(per_sample, y, src, near_wall)
    at_rest = AT_REST_FRACTION * math.sqrt(float(np.linalg.norm(src.g)) * src.d)
    h_bed, h_bed_method = bed_height(y, central["phi"], central["u_p"], at_rest)
    central["static"] = static_mask(y, h_bed, src.d)
    central["near_wall"] = near_wall
    bands = {}
    for name in BAND_VARIABLES:
        bands[f"{name}_lo"], bands[f"{name}_hi"] = timestats.confidence_band(
            samples_derived[name], central[name])
    ds = _dataset(src, y, central, bands, indices, flux, hg, t0, t1, h_bed, h_bed_method)
    if output is not None:
        write_profiles(ds, output)
    return ds


def _series(src: RunSource, t_sample: np.ndarray, q_sample: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    if "t" in src.series and "q" in src.series and len(src.series["t"]) == len(src.series["q"]):
        return src.series["t"], src.series["q"]
    return t_sample, q_sample


def _dataset(src: RunSource, y: np.ndarray, central: dict[str, np.ndarray],
             bands: dict[str, np.ndarray], indices: np.ndarray, flux: np.ndarray, hg: float,
             t0: float, t1: float, h_bed: float, h_bed_method: str) -> xr.Dataset:
    t_sample = src.times[indices]
    t_series, q_series = _series(src, t_sample, flux)
    data = {}
    for name, value in {**central, **bands}.items():
        base = name[:-3] if name.endswith(("_lo", "_hi")) else name
        meaning, units, eq = VARIABLES[base]
        attrs = {"long_name": meaning + (" (95 % band)" if base != name else ""),
                 "units": units, "equation": eq}
        data[name] = xr.Variable(("y",), np.asarray(value), attrs)
    data["q_sample"] = xr.Variable(("t_sample",), flux, {"units": VARIABLES["q_sample"][1]})
    data["q_series"] = xr.Variable(("t_series",), q_series, {"units": "d² Γ̇"})
    data["q_conv"] = xr.Variable(("t_series",), timestats.f_conv(t_series, q_series),
                                 {"units": "d² Γ̇", "equation": "8"})
    grav = float(np.linalg.norm(src.g))
    rho_p = src.rho_p
    inside = ~central["near_wall"]
    attrs = {
        "Re_p": src.rho_f * src.shear_rate * src.d**2 / src.eta_f,
        "theta": src.eta_f * src.shear_rate / ((rho_p - src.rho_f) * grav * src.d),
        "density_ratio": src.density_ratio, "eta_f": src.eta_f, "rho_f": src.rho_f,
        "d": src.d, "g": src.g, "box": np.asarray(src.box), "hg": hg, "t0": t0, "t1": t1,
        "samples": int(len(indices)), "h_bed": h_bed, "h_bed_method": h_bed_method,
        "source_run": str(src.path), "has_fluid": int(src.y_planes is not None),
        "q_mean": float(flux.mean()),
        "q_lag1_autocorrelation": timestats.lag_autocorrelation(flux),
    }
    for phase in "fp":
        for i in "xy":
            z = central[f"zeta_b_{phase}_{i}"][inside]
            attrs[f"max_abs_zeta_b_{phase}_{i}"] = float(np.max(np.abs(z))) if z.size else np.nan
    return xr.Dataset(data, coords={"y": ("y", y, {"units": "d"}),
                                    "t_sample": ("t_sample", t_sample),
                                    "t_series": ("t_series", t_series)}, attrs=attrs)
