"""The reproduction chain: run (or resume) → upscale at each h_g → fit → measurements → records.

``reproduce(case, quick, runs)``:

1. **run** the case's config to its ``t_end`` into ``<runs>/<case>.h5``, resuming from
   ``<runs>/<case>.chk.h5`` when an earlier sitting left one; a run file that already reaches
   ``t_end`` is not run again. Each sitting's wall time and simulated span are appended to
   ``<runs>/<case>.sittings.json``, so the cost of a chained run is known;
2. **upscale** over the case's window (the paper's [550, 1300]/Γ̇, 150 snapshots) at every h_g
   (d, d/2, d/4, d/10: the h_g study of the paper's Appendix B);
3. **fit** the laws to the h_g = d profiles (``bedload.rheology.command.fit_cases``);
4. **measure** what the paper reports (``measure``) and compare the values that have a band
   (``PAPER_VALUES``) as validation records; write the records, a summary of every measured
   number (``docs/reproduction/<case>.json``) and the figures in the paper's layout
   (``docs/reproduction/<case>/``).

The quick form runs the same chain on the case's small box (``QUICK_OVERRIDES``) with plumbing
records only, and writes nothing under docs/ unless asked to.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bedload import build_simulation
from bedload.config import load_config
from bedload.continuum import solve
from bedload.errors import BedloadError
from bedload.io.checkpoint import load_checkpoint
from bedload.io.paths import kept_checkpoint_path
from bedload.io.runfile import open_run
from bedload.plots import all_families
from bedload.reproduction.cases import CASES, PAPER, ReproductionCase
from bedload.rheology.command import FitSettings, fit_cases
from bedload.rheology.profiles import read_profiles
from bedload.scenes import get_kind
from bedload.scenes.continuum_1d import cell_and_laws
from bedload.scenes.refine import start_from as start_from_checkpoint
from bedload.upscaling.pipeline import upscale
from bedload.upscaling.profiles_file import open_profiles
from bedload.upscaling.timestats import f_conv
from bedload.validation import Record, compare

LOGGER = logging.getLogger(__name__)

FIGURE_FAMILIES = ("flux", "profiles", "balances", "hg-sensitivity", "fluid-viscosity",
                   "granular", "mixture-viscosity", "mixture-friction", "phi-m",
                   "friction-viscosity", "mixture-models")
"""The figure families of ``bedload plot`` drawn for a reproduction (Figs. 1(d), 2–7, 10–16, 20)."""

STATIC_EDGE_K = 1e-5
"""K below which the paper calls the bed static (Sec. IV B 2)."""

PHI_PROBE = 0.3
"""φ at which the paper quotes η_eq^f and η_eq^m (Sec. IV B)."""


@dataclass(frozen=True)
class Paths:
    """Where a reproduction's run, checkpoint, sittings, profiles and fits files go."""

    runs: Path
    name: str

    @property
    def run(self) -> Path:
        return self.runs / f"{self.name}.h5"

    @property
    def checkpoint(self) -> Path:
        return self.runs / f"{self.name}.chk.h5"

    @property
    def sittings(self) -> Path:
        return self.runs / f"{self.name}.sittings.json"

    def profiles(self, hg: float) -> Path:
        return self.runs / f"{self.name}_profiles_hg{hg:g}.h5"

    @property
    def fits(self) -> Path:
        return self.runs / f"{self.name}_fits.json"


def case_config(case: ReproductionCase, quick: bool, paths: Paths) -> Any:
    """The case's config (the quick form's overrides applied), writing to ``paths.run``."""
    config = load_config(case.config_path())
    changes: dict[str, dict[str, Any]] = {k: dict(v) for k, v in case.quick_overrides.items()} if quick else {}
    changes.setdefault("run", {})["output"] = str(paths.run)
    return config.replace(**changes)


def simulated_end(run_path: Path) -> float:
    """The last time a run file holds in its series or snapshots (−inf if none or unreadable)."""
    try:
        with open_run(run_path) as run:
            times = np.concatenate([run.series["t"], run.snapshot_times])
    except BedloadError:
        return -math.inf
    return float(times.max()) if len(times) else -math.inf


def config_changes(run_path: Path) -> list[dict[str, Any]]:
    """The config changes made on resume that the run file records (``{"key", "old", "new",
    "time"}`` each; ``bedload run --resume --allow-config-change``)."""
    with open_run(run_path) as run:
        return json.loads(run.attrs.get("config_changes", "[]"))


def run_case(config: Any, paths: Paths, start_from: Path | None = None,
             wall_limit_s: float | None = None) -> dict[str, Any]:
    """Run (or resume, or skip) the simulation; returns this sitting's entry of the sittings
    file, which is rewritten at every checkpoint (a killed sitting keeps its entry up to its
    last checkpoint) and at the end. ``start_from``: a first sitting starts from this other
    run's checkpoint instead of initialising."""
    t_end = float(config["run"]["t_end"])
    reached = simulated_end(paths.run) if paths.run.exists() else -math.inf
    if reached >= t_end * (1 - 1e-9):
        LOGGER.info(f"{paths.run}: already at t = {reached:g} (t_end = {t_end:g}); not run again")
        return {}
    resume = paths.checkpoint if paths.checkpoint.exists() and paths.run.exists() else None
    if resume is None and paths.run.exists():
        raise BedloadError(f"{paths.run} exists but has no checkpoint beside it to resume from "
                           f"({paths.checkpoint}); move it away to start the run afresh")
    paths.runs.mkdir(parents=True, exist_ok=True)
    simulation = build_simulation(config)
    start_wall = time.perf_counter()
    origin = resume if resume is not None else start_from
    t_from = float(load_checkpoint(origin)["simulation"]["time"]) if origin is not None else 0.0
    entries = json.loads(paths.sittings.read_text()) if paths.sittings.exists() else []
    entry = {"started": time.strftime("%Y-%m-%d %H:%M:%S"), "resumed": resume is not None,
             "t_from": t_from, "t_to": t_from, "wall_s": 0.0,
             "initialisation_included": origin is None, "threads": _threads()}
    entries.append(entry)

    def record(sim: Any = None) -> None:
        entry["t_to"] = float(simulation.model.time)
        entry["wall_s"] = time.perf_counter() - start_wall
        _write_json(paths.sittings, entries)

    simulation.before_checkpoint.append(record)
    simulation.wall_limit_s = wall_limit_s
    if resume is not None:
        LOGGER.info(f"resuming {paths.run} from {resume} at t = {t_from:g}")
    elif start_from is not None:
        LOGGER.info(f"starting {paths.run} from {start_from} at t = {t_from:g}")
    try:
        if resume is None and start_from is not None:
            start_from_checkpoint(simulation, get_kind(config.kind), start_from)
        else:
            simulation.run(resume=resume)
    finally:
        record()
    entry["stopped_at_wall_limit"] = simulation.stopped_at_wall_limit
    return entry


def source_checkpoint(case: ReproductionCase, quick: bool, runs: Path) -> Path | None:
    """The kept checkpoint a segment starts from (running the source's quick form first in a
    quick chain); None for a case that initialises itself."""
    if case.start_from is None:
        return None
    source_name, time_full = case.start_from
    source = CASES[source_name]
    source_paths = Paths(runs, source.name + ("_quick" if quick else ""))
    source_config = case_config(source, quick, source_paths)
    kept = kept_checkpoint_path(source_config, case.quick_start if quick else time_full)
    if not kept.exists() and quick:
        run_case(source_config, source_paths)
    if not kept.exists():
        raise BedloadError(f"{kept}: no kept checkpoint of {source_name} to start from; run "
                           f"`bedload reproduce {source_name}` past t = {time_full:g} first")
    return kept


def _threads() -> int:
    import numba

    return int(numba.get_num_threads())


def _write_json(path: Path, value: Any) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(value, indent=1) + "\n")
    tmp.replace(path)


def upscale_all(paths: Paths, hgs: tuple[float, ...], window: tuple[float, float],
                samples: int) -> dict[float, Path]:
    """Profiles files at every h_g over ``window`` (at most ``samples`` snapshots, fewer when the
    window holds fewer); an h_g below the run's grid spacing (d/10 at d/Δx = 5) is left out
    with a log line, as ``upscale`` refuses it."""
    with open_run(paths.run) as run:
        times = run.snapshot_times
        dy = float(run.geometry["dx"])
    inside = int(np.sum((times >= window[0] - 1e-9) & (times <= window[1] + 1e-9)))
    out = {}
    for hg in hgs:
        if hg < dy * (1 - 1e-9):
            LOGGER.info(f"h_g = {hg:g} d left out: below the grid spacing {dy:g} d of the run")
            continue
        target = paths.profiles(hg)
        clock = time.perf_counter()
        upscale(paths.run, hg=hg, window=window, samples=min(samples, inside), output=target)
        LOGGER.info(f"upscaled at h_g = {hg:g} d in {time.perf_counter() - clock:.1f} s: {target}")
        out[hg] = target
    return out


def fit(profiles: Path, target: Path) -> dict[str, Any]:
    """The per-case fits of ``bedload fit`` on one profiles file (failed fits kept as errors)."""
    result = fit_cases([read_profiles(profiles)], FitSettings(keep_going=True))
    target.write_text(json.dumps(result, indent=1) + "\n")
    return result


# ---------------------------------------------------------------------- measurements
def _value_at_phi(phi: np.ndarray, values: np.ndarray, probe: float, keep: np.ndarray) -> float:
    """``values`` where φ first reaches ``probe`` coming down from the clear fluid (linear
    interpolation between the two heights that bracket it), NaN if φ never crosses it."""
    idx = np.nonzero(keep & np.isfinite(phi) & np.isfinite(values))[0]
    for a, b in zip(idx[::-1][1:], idx[::-1][:-1], strict=False):  # from the top down
        lo, hi = phi[b], phi[a]
        if (lo - probe) * (hi - probe) <= 0 and lo != hi:
            w = (probe - lo) / (hi - lo)
            return float(values[b] + w * (values[a] - values[b]))
    return math.nan


def flux_plateau(t: np.ndarray, q: np.ndarray, window: tuple[float, float]) -> dict[str, float]:
    """Mean q over the window with its 95 % interval (the series cut into at most 30 blocks,
    taken as longer than its correlation time; Student's t over the block means), and where the
    plateau of q_conv (eq. 8) starts: going back in time from the window's start, the earliest
    time down to which q_conv stays inside that interval (the paper reads its plateau the same
    way, from t_max towards t = 0)."""
    from scipy import stats

    inside = (t >= window[0]) & (t <= window[1])
    qs, ts = q[inside], t[inside]
    if len(qs) < 4:
        raise BedloadError(f"fewer than 4 series points in the window [{window[0]:g}, {window[1]:g}]")
    blocks = min(30, len(qs) // 2)
    means = np.array([b.mean() for b in np.array_split(qs, blocks)])
    mean = float(qs.mean())
    half = float(stats.t.ppf(0.975, blocks - 1) * means.std(ddof=1) / math.sqrt(blocks))
    conv = f_conv(t, q)
    inside_band = (conv >= mean - half) & (conv <= mean + half)
    first = int(np.searchsorted(t, window[0]))
    start_index = first
    while start_index > 0 and inside_band[start_index - 1]:
        start_index -= 1
    start = float(t[start_index]) if inside_band[first] else math.nan
    return {"q_mean": mean, "q_ci_low": mean - half, "q_ci_high": mean + half,
            "q_blocks": float(blocks), "plateau_start": start, "window_t0": float(ts[0]),
            "window_t1": float(ts[-1])}


def measure(profiles_by_hg: dict[float, Any], fits_file: dict[str, Any],
            window: tuple[float, float]) -> dict[str, Any]:
    """Every number the reproduction reports, from the h_g = d profiles (``xarray`` datasets by
    h_g) and the fits; NaN where a quantity cannot be had (e.g. φ never reaches 0.3)."""
    ds = profiles_by_hg[min(profiles_by_hg, key=lambda h: abs(h - 1.0))]
    a = ds.attrs
    eta_f = float(a["eta_f"])
    grav = float(np.linalg.norm(np.asarray(a["g"], dtype=float)))
    rho_f = float(a["rho_f"])
    phi = ds["phi"].values
    keep = ~(ds["static"].values.astype(bool) | ds["near_wall"].values.astype(bool))
    interior = ~ds["near_wall"].values.astype(bool)
    out: dict[str, Any] = {"h_bed": float(a["h_bed"]), "hg": float(a["hg"]),
                           "samples": int(a["samples"]), "t0": float(a["t0"]), "t1": float(a["t1"]),
                           "q_lag1_autocorrelation": float(a["q_lag1_autocorrelation"])}
    out.update(flux_plateau(ds["t_series"].values, ds["q_series"].values, window))
    v_s = (float(a["density_ratio"]) - 1.0) * grav / (18.0 * eta_f)
    out["V_s"] = v_s
    out["q_mean/(V_s d)"] = out["q_mean"] / v_s
    out["eta_eq_f at phi = 0.3"] = _value_at_phi(phi, ds["eta_eq_f"].values / eta_f, PHI_PROBE, keep)
    out["eta_eq_m at phi = 0.3"] = _value_at_phi(phi, ds["eta_eq_m"].values / eta_f, PHI_PROBE, keep)
    out["max granular velocity / (Gamma d)"] = _interior_max(ds)
    for phase in "fp":
        for axis in "xy":
            z = ds[f"zeta_b_{phase}_{axis}"].values[interior]
            out[f"max |zeta_b^{{{phase},{axis}}}| / (rho_f g) away from the walls"] = (
                float(np.nanmax(np.abs(z))) / (rho_f * grav) if z.size else math.nan)
            zic = ds[f"zeta_ic_{phase}_{axis}"].values[interior]
            out[f"max |zeta_ic^{{{phase},{axis}}}| / (rho_f g d) away from the walls"] = (
                float(np.nanmax(np.abs(zic))) / (rho_f * grav) if zic.size else math.nan)
    k = ds["K"].values
    above = keep & np.isfinite(k) & (k > STATIC_EDGE_K)
    out["phi at the static-zone edge K = 1e-5"] = (float(np.nanmax(phi[above])) if above.any()
                                                   else math.nan)
    out["drag / Richardson-Zaki (median over the moving layer)"] = _drag_ratio(ds)
    out["drag / Richardson-Zaki by h_g"] = {f"{hg:g}": _drag_ratio(p)
                                            for hg, p in sorted(profiles_by_hg.items())}
    case_fits = fits_file["cases"][0]["fits"]
    for fit_name, names in (("beta", ("beta",)), ("phi_k", ("phi_c", "b")),
                            ("mu_k", ("mu1", "mu2", "sqrt_k0")), ("phi_m", ("phi_m",))):
        entry = case_fits.get(fit_name, {})
        for name in names:
            param = entry.get("parameters", {}).get(name) if "parameters" in entry else None
            out[name] = float(param["value"]) if param else math.nan
            out[f"{name} ci"] = [param["ci_low"], param["ci_high"]] if param else None
        if "error" in entry:
            out[f"{fit_name} error"] = entry["error"]
    out["max granular velocity by h_g"] = {f"{hg:g}": _interior_max(p)
                                           for hg, p in sorted(profiles_by_hg.items())}
    return out


def _drag_ratio(ds: Any) -> float:
    """Median of n⟨f_1⟩^p_x over the Richardson–Zaki drag of the measured slip (App. C, eq. C2)
    where grains move (φ > 0.05, outside the static zone and the walls' reach)."""
    phi = ds["phi"].values
    keep = ~(ds["static"].values.astype(bool) | ds["near_wall"].values.astype(bool))
    drag, rz = ds["nf1_x"].values, ds["drag_rz"].values
    moving = keep & np.isfinite(drag) & np.isfinite(rz) & (phi > 0.05) & (np.abs(rz) > 0)
    return float(np.median(drag[moving] / rz[moving])) if moving.any() else math.nan


def _interior_max(ds: Any) -> float:
    """Largest ⟨u_px⟩^p away from the walls (NaN if no such height has grains)."""
    u_p = np.where(ds["near_wall"].values.astype(bool), np.nan, ds["u_p"].values)
    return float(np.nanmax(u_p)) if np.isfinite(u_p).any() else math.nan


def rung0_beside(config: Any, measured: dict[str, Any], profiles: Any) -> dict[str, Any]:
    """Rung 0 (``bedload.continuum``) of the same cell with the paper's laws and with this run's
    own fits: its flux, bed surface and φ, u profiles against the run's (h_g = d), and its cost."""
    import time
    from dataclasses import replace

    cell, paper_law = cell_and_laws(config)
    laws_by_name = {"paper's laws": paper_law}
    fitted = {k: measured.get(k) for k in ("beta", "phi_c", "b", "mu1", "mu2", "sqrt_k0")}
    if all(v is not None and math.isfinite(v) and v > 0 for v in fitted.values()):
        laws_by_name["this run's fits"] = replace(paper_law, **fitted)
    y = profiles["y"].values
    phi_run, u_run = profiles["phi"].values, profiles["u_vol"].values
    inside = ~profiles["near_wall"].values.astype(bool)
    out = {}
    for name, law in laws_by_name.items():
        clock = time.perf_counter()
        try:
            s = solve(cell, law)
        except (BedloadError, ValueError, ArithmeticError) as exc:
            out[name] = {"error": str(exc)}
            continue
        wall = time.perf_counter() - clock
        phi0, u0 = np.interp(y, s.y, s.phi), np.interp(y, s.y, s.u)
        out[name] = {"q/(V_s d)": s.flux / measured["V_s"], "bed surface": s.bed_surface,
                     "wall_s": wall,
                     "max |phi - phi_run|": _largest(np.abs(phi0 - phi_run)[inside]),
                     "max |u - u_run| / lid": _largest(np.abs(u0 - u_run)[inside])
                     / cell.lid_speed}
    return out


def _largest(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else math.nan


def paper_records(case: ReproductionCase, measured: dict[str, Any]) -> list[Record]:
    """One record per paper value that has a band; ``parameters`` say over which window and how
    many snapshots it was averaged (an interim analysis is told apart from the protocol's)."""
    name = case.validation_name
    averaged = {"window": [measured["t0"], measured["t1"]], "snapshots": measured["samples"],
                "protocol_window": list(case.window)}
    records = []
    for pv in case.paper_values:
        if pv.tolerance is None:
            continue
        records.append(compare(name, pv.quantity, pv.kind, measured.get(pv.quantity, math.nan),
                               pv.value, pv.tolerance, pv.source, resolution=case.resolution,
                               parameters=averaged))
    return records


def plumbing_records(case: ReproductionCase, profiles: Any, expected_samples: int) -> list[Record]:
    """Checks of the chain itself, each against a value obtained without the upscaling:

    - the mean flux of the snapshots the upscaling averaged equals the mean of the run's own
      series q at the same times (two writers of the run file, one selection of the window);
    - the number of snapshots averaged is the number the window holds at the snapshot spacing.
    """
    name = case.validation_name
    t_sample = profiles["t_sample"].values
    with open_run(profiles.attrs["source_run"]) as run:
        series = run.series
    index = np.searchsorted(series["t"], t_sample - 1e-9)
    matched = np.abs(series["t"][np.minimum(index, len(series["t"]) - 1)] - t_sample) < 1e-9
    q_series = float(np.mean(series["q"][index])) if matched.all() else math.nan
    return [
        compare(name, "mean q of the averaged snapshots / mean series q at their times",
                "relative", float(profiles.attrs["q_mean"]) / q_series, 1.0, 1e-9,
                "exact: the run file's series (written every step by the model's diagnostics)",
                resolution=case.resolution),
        compare(name, "snapshots averaged", "absolute", float(len(t_sample)),
                float(expected_samples), 0.0,
                "exact: the window over the snapshot spacing", resolution=case.resolution),
    ]


def draw_figures(paths_by_hg: dict[float, Path], fits_path: Path, output: Path) -> list[Path]:
    """Every figure family of ``FIGURE_FAMILIES`` into ``output`` (failures logged, not fatal:
    a figure that needs data the run lacks is a result to show, not a reason to stop)."""
    families = all_families()
    d_file = paths_by_hg[min(paths_by_hg, key=lambda h: abs(h - 1.0))]
    written: list[Path] = []
    output.mkdir(parents=True, exist_ok=True)
    for family in FIGURE_FAMILIES:
        inputs = {"hg-sensitivity": list(paths_by_hg.values()), "granular": [d_file, fits_path],
                  "fluid-viscosity": [d_file, fits_path], "phi-m": [d_file, fits_path]}
        files = inputs.get(family, [d_file])
        try:
            written += families[family].draw(files, output)
        except BedloadError as exc:
            LOGGER.info(f"figure family {family}: not drawn ({exc})")
    return written


def reproduce(case: ReproductionCase, quick: bool, runs: Path, docs: Path | None,
              run: bool = True, window: tuple[float, float] | None = None,
              wall_limit_s: float | None = None) -> tuple[list[Record], dict[str, Any]]:
    """The whole chain (module docstring); returns the records and the summary.

    ``docs`` (None: nothing written there) receives ``<case>.json`` and the figures folder;
    ``run`` False only upscales and fits an existing run file (e.g. a run still going on);
    ``window`` replaces the case's averaging window (an interim analysis); ``wall_limit_s``
    stops the run with a checkpoint before that much wall time (then nothing is averaged, and
    the summary says ``stopped_at_wall_limit``: run the chain again to go on)."""
    paths = Paths(runs, case.name + ("_quick" if quick else ""))
    config = case_config(case, quick, paths)
    if run:
        start = source_checkpoint(case, quick, runs) if not paths.checkpoint.exists() else None
        sitting = run_case(config, paths, start, wall_limit_s)
        if sitting.get("stopped_at_wall_limit"):
            return [], {"case": case.name, "form": "quick" if quick else "full",
                        "stopped_at_wall_limit": True}
    elif not paths.run.exists():
        raise BedloadError(f"{paths.run}: no run file to upscale")
    protocol = case.quick_window if quick else case.window
    window = window or protocol
    end = simulated_end(paths.run)
    if end < window[1] * (1 - 1e-9):
        window = (window[0], end)
        LOGGER.info(f"{paths.run} reaches t = {end:g} only: averaging over [{window[0]:g}, {end:g}]")
    profiles = upscale_all(paths, case.quick_hg if quick else case.hg, window,
                           case.quick_samples if quick else case.samples)
    datasets = {hg: open_profiles(p) for hg, p in profiles.items()}
    fits_result = fit(profiles[min(profiles, key=lambda h: abs(h - 1.0))], paths.fits)
    measured = measure(datasets, fits_result, window)
    measured["rung 0"] = rung0_beside(config, measured,
                                      datasets[min(datasets, key=lambda h: abs(h - 1.0))])
    if quick:
        spacing = float(config["run"]["snapshot_interval"])
        expected = (math.floor(window[1] / spacing + 1e-9) - math.ceil(window[0] / spacing - 1e-9)
                    + 1)
        records = plumbing_records(case, datasets[min(datasets, key=lambda h: abs(h - 1.0))],
                                   min(expected, case.quick_samples))
    else:
        records = paper_records(case, measured)
    summary = {
        "case": case.name, "title": case.title, "form": "quick" if quick else "full",
        "resolution": case.resolution, "config": case.config, "paper": PAPER,
        "window": list(window), "protocol_window": list(protocol),
        "t_end": float(config["run"]["t_end"]), "t_reached": end,
        "sittings": json.loads(paths.sittings.read_text()) if paths.sittings.exists() else [],
        "config_changes": config_changes(paths.run),
        "measured": measured,
        "paper_values": [pv.__dict__ for pv in case.paper_values],
        "derived": {k: float(v) for k, v in config.derived.items()},
    }
    if docs is not None:
        docs.mkdir(parents=True, exist_ok=True)
        target = docs / f"{case.name}.json"
        target.write_text(json.dumps(summary, indent=1, default=json_default) + "\n")
        draw_figures(profiles, paths.fits, docs / case.name)
    return records, summary


def json_default(value: Any) -> Any:
    """``json.dumps``' ``default`` for numpy scalars and arrays (the records' numbers)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
