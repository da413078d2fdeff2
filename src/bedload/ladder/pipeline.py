"""The ladder's chain: run rung 1, upscale it, solve rung 0, gather the resolved runs, record.

``run_rung1(case, runs)`` runs (or resumes, or skips) the case's rung-1 run into
``<runs>/<case>_rung1.h5`` through ``bedload.reproduction.pipeline.run_case``, which appends
each sitting's wall time to ``<runs>/<case>_rung1.sittings.json``: the measured cost.

``build_record(case, runs, reproduction_runs, docs)`` gathers every rung of the case into one
record (``docs/ladder/<case>.json``; the layout is ``record_entry``'s):

- rung 0 (``bedload.continuum``) with the paper's laws (the all-case values of Sec. IV B,
  eqs. 37–38, β of eq. 51) and with the reference run's own fits, solved here and timed;
- rung 1, the upscaled (h_g = d) rung-1 run with its flux interval (block means of its series,
  ``flux_plateau``) and its sittings' wall time;
- each resolved run whose reproduction summary exists (``docs/reproduction/<name>.json``: q, its
  95 % interval, the fits, the sittings), with its h_g = d profiles and run file from
  ``reproduction_runs``, or, where its profiles file is not there, its entry in the case's
  previous record (``carried_entry``). The finest one present is the reference.

Every rung's profiles φ, ⟨u_p⟩^p, ⟨u⟩^f are put on the reference's heights (or rung 1's when the
case has no resolved run), and its errors against the reference are ``bedload.ladder.metrics``'.
"""

from __future__ import annotations

import json
import logging
import math
import statistics
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from bedload.config import load_config
from bedload.continuum import solve
from bedload.errors import BedloadError
from bedload.io.runfile import open_run
from bedload.ladder import metrics
from bedload.ladder.cases import PAPER_SAMPLES, RUNG1_KIND, LadderCase
from bedload.ladder.records import RECORD_FORMAT, RUNG0_REPEATS, read_record
from bedload.reproduction.cases import CASES
from bedload.reproduction.pipeline import (
    Paths,
    flux_plateau,
    json_default,
    run_case,
    simulated_end,
    upscale_all,
)
from bedload.scenes.continuum_1d import cell_and_laws
from bedload.upscaling.profiles_file import open_profiles

LOGGER = logging.getLogger(__name__)

HG = 1.0
"""h_g of the profiles compared, in d: the paper's averaging length (Sec. IV)."""

FIT_NAMES = ("beta", "phi_c", "b", "mu1", "mu2", "sqrt_k0")
"""The laws' parameters a resolved run's fits give rung 0 (eqs. 32, 37, 38)."""

PROFILE_NAMES = ("phi", "u_p", "u_f")
"""The profiles of the ladder: φ (eq. 13), ⟨u_px⟩^p (eq. 17), ⟨u_x⟩^f (eq. 16)."""

def rung1_config(case: LadderCase, runs: Path) -> Any:
    """The case's resolved config at rung 1: its scene kind switched (decision 55), its run
    length the case's, its output in ``runs``."""
    paths = Paths(runs, case.rung1_name)
    config = load_config(case.config_path())
    changes: dict[str, dict[str, Any]] = {k: dict(v) for k, v in case.overrides.items()}
    changes.setdefault("scene", {})["kind"] = RUNG1_KIND
    changes.setdefault("run", {}).update({"t_end": case.rung1_t_end, "output": str(paths.run)})
    return config.replace(**changes)


def run_rung1(case: LadderCase, runs: Path, wall_limit_s: float | None = None) -> dict[str, Any]:
    """Run rung 1 of ``case`` to its end (module docstring); this sitting's entry."""
    return run_case(rung1_config(case, runs), Paths(runs, case.rung1_name),
                    wall_limit_s=wall_limit_s)


# ---------------------------------------------------------------------- costs
def sittings_wall(sittings: list[dict[str, Any]], until: float | None = None) -> float:
    """Wall time of a run's sittings (``run_case``'s entries), all of them or, with ``until``,
    those up to that simulated time: a sitting that straddles it counts pro rata of its span
    (a segment started from another run's state at ``until`` owes that run this much)."""
    total = 0.0
    for s in sittings:
        t_from, t_to, wall = float(s["t_from"]), float(s["t_to"]), float(s["wall_s"])
        if until is None or t_to <= until:
            total += wall
        elif t_from < until:
            total += wall * (until - t_from) / (t_to - t_from)
    return total


def resolved_cost(name: str, summary: dict[str, Any], docs: Path) -> tuple[float, str]:
    """Wall time of the resolved run ``name`` and how it was had: its sittings, and for a
    segment started from another case's state, that case's sittings up to the start."""
    own = sittings_wall(summary.get("sittings", []))
    case = CASES.get(name)
    if case is None or case.start_from is None:
        return own, f"the sum of its {_sittings(len(summary.get('sittings', [])))}"
    source, start = case.start_from
    source_summary = _read_summary(docs, source)
    if source_summary is None:
        return own, f"its own sittings only (no summary of {source}, which it starts from)"
    before = sittings_wall(source_summary.get("sittings", []), until=start)
    return own + before, (f"its own sittings ({own:.0f} s) and {source}'s up to t = {start:g}/Γ̇ "
                          f"({before:.0f} s, pro rata of the sitting that passes it)")


def _sittings(count: int) -> str:
    return f"{count} sitting" + ("" if count == 1 else "s")


# ---------------------------------------------------------------------- inputs
def _read_summary(docs: Path, name: str) -> dict[str, Any] | None:
    path = docs / "reproduction" / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def _profiles(path: Path, what: str) -> Any:
    if not path.exists():
        raise BedloadError(f"{path}: no profiles file of {what}")
    return open_profiles(path)


def snapshot_bed_height(run_path: Path, times: np.ndarray) -> dict[str, float] | None:
    """The flux barycentre Σ V_p y_p u_p / Σ V_p u_p of the mobile grains at each snapshot of
    ``times`` in the run file, as ``metrics.block_interval``: the bed height's 95 % interval
    (None when the run file is not here or lacks those snapshots)."""
    if not run_path.exists():
        return None
    try:
        with open_run(run_path) as run:
            stored = run.snapshot_times
            index = np.searchsorted(stored, times - 1e-9)
            if np.any(index >= len(stored)) or np.any(np.abs(stored[index] - times) > 1e-6):
                return None
            static = run.static
            mobile = np.asarray(static["particles/mobile"], dtype=bool)
            volume = np.pi / 6.0 * np.asarray(static["particles/diameter"], dtype=float) ** 3
            num, den = [], []
            for i in index:
                snap = run.snapshot(int(i))
                y = snap["particles/position"][mobile, 1]
                u = snap["particles/velocity"][mobile, 0]
                num.append(float(np.sum(volume[mobile] * y * u)))
                den.append(float(np.sum(volume[mobile] * u)))
    except BedloadError as exc:
        LOGGER.info(f"{run_path}: bed-height interval not had ({exc})")
        return None
    return metrics.block_interval(np.array(num), np.array(den))


def _profile_values(ds: Any, y: np.ndarray) -> dict[str, list[float]]:
    """φ, u_p, u_f and their 95 % bands of a profiles file on the heights ``y``."""
    yy = ds["y"].values
    out = {}
    for name in PROFILE_NAMES:
        for suffix in ("", "_lo", "_hi"):
            if f"{name}{suffix}" in ds:
                out[f"{name}{suffix}"] = _list(metrics.on_heights(y, yy, ds[f"{name}{suffix}"].values))
    return out


def _list(values: np.ndarray) -> list[float | None]:
    """A JSON list: NaN as null."""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]


def _array(values: list[float | None] | None) -> np.ndarray:
    return np.array([math.nan if v is None else v for v in (values or [])], dtype=float)


# ---------------------------------------------------------------------- the rungs
def previous_record(docs: Path, case: LadderCase) -> dict[str, Any] | None:
    """The case's record as last written (``docs/ladder/<case>.json``), or None."""
    path = docs / "ladder" / f"{case.name}.json"
    return read_record(path) if path.exists() else None


def carried_entry(previous: dict[str, Any] | None, key: str) -> dict[str, Any] | None:
    """A resolved run's entry of the ``previous`` record (its profiles on that record's
    heights, its q and h_bed with their intervals), for when the run's profiles file is not in
    the runs folder given: the resolved runs take hours to days, their records are the source
    (decision 99). None if the previous record has no such entry."""
    if previous is None:
        return None
    entry = next((e for e in previous["rungs"] if e.get("key") == key and "profiles" in e), None)
    if entry is None:
        return None
    carried = {k: v for k, v in entry.items() if k != "errors"}
    # carried again, it keeps the record it first came from
    origin = entry.get("carried_from", f"docs/ladder/{previous['case']}.json of "
                       f"{previous['generated']}").split(" (")[0]
    carried["carried_from"] = f"{origin} (its profiles file was not in the runs folder given)"
    return carried


def resolved_entry(name: str, summary: dict[str, Any], reproduction_runs: Path,
                   docs: Path, previous: dict[str, Any] | None = None
                   ) -> tuple[dict[str, Any], Any | None]:
    """A resolved run's entry (without errors) and its profiles dataset; the ``previous``
    record's entry and None when the profiles file is not there (``carried_entry``)."""
    path = reproduction_runs / f"{name}_profiles_hg{HG:g}.h5"
    if not path.exists():
        carried = carried_entry(previous, f"dx{summary['resolution']}")
        if carried is not None:
            return carried, None
    ds = _profiles(path, f"the resolved run {name} (give --reproduction-runs DIR)")
    m = summary["measured"]
    wall, how = resolved_cost(name, summary, docs)
    times = ds["t_sample"].values
    entry = {
        "key": f"dx{summary['resolution']}", "rung": "resolved",
        "label": f"resolved, d/Δx = {summary['resolution']}", "resolution": summary["resolution"],
        "source": f"docs/reproduction/{name}.json; {name}_profiles_hg{HG:g}.h5",
        "window": summary["window"], "samples": m["samples"],
        "t_reached": summary["t_reached"], "t_end": summary["t_end"],
        "q": m["q_mean"], "q_band": [m["q_ci_low"], m["q_ci_high"]],
        **_bed_height(ds, reproduction_runs / f"{name}.h5", times),
        "wall_s": wall, "wall_note": how,
        "max |zeta_b^{f,x}| / (rho_f g)": float(ds.attrs["max_abs_zeta_b_f_x"])
        / float(np.linalg.norm(ds.attrs["g"])),
        "fits": {k: m.get(k) for k in FIT_NAMES},
    }
    return entry, ds


def _bed_height(ds: Any, run_path: Path, times: np.ndarray) -> dict[str, Any]:
    """h_bed of a run with grains: the grains' flux barycentre over the averaged snapshots and
    its interval (``snapshot_bed_height``) where the run file is here; else the profiles
    file's (the same barycentre of the smoothed profiles), without an interval."""
    from_profiles = float(ds.attrs["h_bed"])
    grains = snapshot_bed_height(run_path, times)
    if grains is None:
        return {"h_bed": from_profiles, "h_bed_band": None, "h_bed (profiles)": from_profiles,
                "h_bed_from": "the profiles file (run file not here: no interval)"}
    return {"h_bed": grains["value"], "h_bed_band": [grains["low"], grains["high"]],
            "h_bed (profiles)": from_profiles, "h_bed_from": "the grains of the averaged snapshots"}


def rung1_entry(case: LadderCase, runs: Path) -> tuple[dict[str, Any], Any | None]:
    """Rung 1's entry (without errors) and its profiles (None while its run is not done)."""
    paths = Paths(runs, case.rung1_name)
    window = case.rung1_window()
    entry: dict[str, Any] = {"key": "rung1", "rung": "1", "label": "rung 1, unresolved",
                             "resolution": None, "t_end": case.rung1_t_end,
                             "window": list(window), "protocol_reason": case.rung1_reason}
    if not paths.run.exists():
        entry["status"] = f"not run yet (`bedload ladder {case.name} --run`)"
        return entry, None
    reached = simulated_end(paths.run)
    entry["t_reached"] = reached
    if reached < case.rung1_t_end * (1 - 1e-9):
        entry["status"] = (f"running: t = {reached:.4g} of {case.rung1_t_end:g}/Γ̇ "
                           f"(`bedload ladder {case.name} --run` goes on)")
        return entry, None
    profile_path = paths.profiles(HG)
    if not profile_path.exists() or profile_path.stat().st_mtime < paths.run.stat().st_mtime:
        upscale_all(paths, (HG,), window, PAPER_SAMPLES)
    ds = _profiles(profile_path, f"rung 1 of {case.name}")
    q = flux_plateau(ds["t_series"].values, ds["q_series"].values, window)
    sittings = json.loads(paths.sittings.read_text()) if paths.sittings.exists() else []
    entry.update({
        "source": f"{paths.run.name}; {profile_path.name}", "samples": int(ds.attrs["samples"]),
        "q": q["q_mean"], "q_band": [q["q_ci_low"], q["q_ci_high"]],
        **_bed_height(ds, paths.run, ds["t_sample"].values),
        "wall_s": sittings_wall(sittings) if sittings else None,
        "wall_s per 1/Γ̇": sittings_wall(sittings) / reached if sittings else None,
        "wall_note": (f"the sum of its {_sittings(len(sittings))}, beside other runs"
                      if sittings else "no sittings file: cost not measured"),
        "max |zeta_b^{f,x}| / (rho_f g)": float(ds.attrs["max_abs_zeta_b_f_x"])
        / float(np.linalg.norm(ds.attrs["g"])),
    })
    return entry, ds


def rung0_entries(case: LadderCase, fits: dict[str, Any] | None, fits_from: str | None,
                  y: np.ndarray) -> list[dict[str, Any]]:
    """Rung 0 with the paper's laws and, given the reference run's ``fits``, with those."""
    cell, paper = cell_and_laws(load_config(case.config_path()))
    variants = [("rung0_paper", "rung 0, the paper's laws", paper,
                 "the paper's all-case values (Sec. IV B, eqs. 37, 38), β from eq. (51)")]
    if fits is not None:
        usable = {k: fits.get(k) for k in FIT_NAMES}
        if all(v is not None and math.isfinite(v) and v > 0 for v in usable.values()):
            variants.append(("rung0_fits", "rung 0, the reference's fits", replace(paper, **usable),
                             f"the fits of {fits_from} (h_g = d)"))
    out = []
    for key, label, law, laws_note in variants:
        entry: dict[str, Any] = {"key": key, "rung": "0", "label": label, "resolution": None,
                                 "laws": {k: getattr(law, k) for k in (*FIT_NAMES, "alpha")},
                                 "laws_note": laws_note, "source": "bedload.continuum.solve"}
        walls, cpus = [], []
        try:
            for _ in range(RUNG0_REPEATS):
                clock, cpu = time.perf_counter(), time.process_time()
                s = solve(cell, law)
                walls.append(time.perf_counter() - clock)
                cpus.append(time.process_time() - cpu)
        except (BedloadError, ValueError, ArithmeticError) as exc:
            entry["status"] = f"no solution: {exc}"
            out.append(entry)
            continue
        u_p = np.where(s.phi > 0.0, s.u, np.nan)
        entry.update({
            "q": s.flux, "q_band": None,
            "h_bed": metrics.flux_barycentre(s.y, s.phi, u_p), "h_bed_band": None,
            "bed_surface": s.bed_surface, "tau": s.tau,
            "surface": metrics.surface_height(s.y, s.phi),
            "wall_s": statistics.median(walls), "cpu_s": statistics.median(cpus),
            "wall_note": f"the median of {RUNG0_REPEATS} solves (CPU time "
                         f"{statistics.median(cpus):.3g} s)",
            "profiles": {"phi": _list(metrics.on_heights(y, s.y, s.phi)),
                         "u_p": _list(metrics.on_heights(y, s.y, u_p)),
                         "u_f": _list(metrics.on_heights(y, s.y, s.u))},
        })
        out.append(entry)
    return out


def rung_errors(entry: dict[str, Any], reference: dict[str, Any], near_wall: np.ndarray) -> dict[str, Any]:
    """``entry``'s errors against ``reference`` (both record entries on the same heights):
    q and h_bed with the reference's intervals, the surface (half-φ height) without one; φ over the heights away from the walls, u_p
    where the reference's φ ≥ ``metrics.DENSE_PHI`` too, u_f away from the walls."""
    p, r = entry["profiles"], reference["profiles"]
    interior = ~near_wall
    ref_phi = _array(r["phi"])
    masks = {"phi": interior, "u_p": interior & (np.nan_to_num(ref_phi) >= metrics.DENSE_PHI),
             "u_f": interior}
    out = {"q": metrics.scalar_error(entry["q"], reference["q"], reference.get("q_band")),
           "h_bed": metrics.scalar_error(entry["h_bed"], reference["h_bed"],
                                         reference.get("h_bed_band")),
           "surface": metrics.scalar_error(entry["surface"], reference["surface"])}
    for name in PROFILE_NAMES:
        out[name] = metrics.profile_error(_array(r[name]), _array(p[name]), masks[name],
                                          _array(r.get(f"{name}_lo")) if r.get(f"{name}_lo") else None,
                                          _array(r.get(f"{name}_hi")) if r.get(f"{name}_hi") else None)
    return out


# ---------------------------------------------------------------------- the record
def sweep_entry(case: LadderCase, sweep_runs: Path, previous: dict[str, Any] | None
                ) -> tuple[dict[str, Any], Any | None] | None:
    """The case's run of the Table I sweep as a resolved entry (without errors) and its
    profiles, from the sweep's marker (``bedload.sweep.tasks``: window, profiles, run,
    sittings); the previous record's entry where the sweep's files are not here; None if
    neither."""
    resolution = round(float(case.sweep.rsplit("_dx", 1)[1]))  # the sweep's <stem>_dx<N>
    marker_path = sweep_runs / f"{case.sweep}.sweep.json"
    if not marker_path.exists():
        carried = carried_entry(previous, f"dx{resolution}")
        return None if carried is None else (carried, None)
    marker = json.loads(marker_path.read_text())
    outputs = marker["outputs"]
    ds = _profiles(Path(outputs["profiles"]), f"the sweep run {case.sweep}")
    window = tuple(marker["protocol"]["window"])
    q = flux_plateau(ds["t_series"].values, ds["q_series"].values, window)
    sittings = json.loads(Path(outputs["sittings"]).read_text())
    fits = json.loads(Path(outputs["fits"]).read_text()) if Path(outputs["fits"]).exists() else {}
    entry = {
        "key": f"dx{resolution}", "rung": "resolved",
        "label": f"resolved, d/Δx = {resolution} (sweep, t = {marker['t_end']:g}/Γ̇)",
        "resolution": resolution,
        "source": f"sweep: {marker_path.name}; {Path(outputs['profiles']).name}",
        "window": list(window), "samples": int(ds.attrs["samples"]),
        "t_reached": marker["t_reached"], "t_end": marker["t_end"],
        "q": q["q_mean"], "q_band": [q["q_ci_low"], q["q_ci_high"]],
        **_bed_height(ds, Path(outputs["run"]), ds["t_sample"].values),
        "wall_s": sittings_wall(sittings),
        "wall_note": f"the sum of its {_sittings(len(sittings))} in the sweep, one thread",
        "max |zeta_b^{f,x}| / (rho_f g)": float(ds.attrs["max_abs_zeta_b_f_x"])
        / float(np.linalg.norm(ds.attrs["g"])),
        "fits": _sweep_fits(fits),
    }
    return entry, ds


def _sweep_fits(fits: dict[str, Any]) -> dict[str, Any]:
    """The laws' parameters (``FIT_NAMES``) of a ``bedload fit`` file's single case, None where
    a fit was not made."""
    values: dict[str, Any] = {}
    for case in fits.get("cases", [])[:1]:
        for family in case.get("fits", {}).values():
            for name, parameter in family.get("parameters", {}).items():
                if name in FIT_NAMES:
                    values[name] = parameter["value"]
    return {k: values.get(k) for k in FIT_NAMES}


def build_record(case: LadderCase, runs: Path, reproduction_runs: Path, docs: Path,
                 sweep_runs: Path | None = None) -> dict[str, Any]:
    """The case's record (module docstring); written by ``write_record``."""
    resolved = []
    for name in case.resolved:
        summary = _read_summary(docs, name)
        if summary is None:
            LOGGER.info(f"{case.name}: no summary docs/reproduction/{name}.json; left out")
            continue
        if summary.get("form") != "full":
            LOGGER.info(f"{case.name}: {name}'s summary is of its {summary.get('form')} form; left out")
            continue
        resolved.append((name, summary))
    reference_name = resolved[-1][0] if resolved else None
    rung1, rung1_ds = rung1_entry(case, runs)
    previous = previous_record(docs, case)
    datasets = []
    entries: list[dict[str, Any]] = []
    for name, summary in resolved:
        entry, ds = resolved_entry(name, summary, reproduction_runs, docs, previous)
        entries.append(entry)
        if ds is not None:
            datasets.append((entry, ds))
    swept = (sweep_entry(case, sweep_runs, previous)
             if not resolved and case.sweep and sweep_runs is not None else None)
    if swept is not None:
        reference_name = case.sweep
        entries.append(swept[0])
        if swept[1] is not None:
            datasets.append(swept)
    if rung1_ds is not None:
        datasets.append((rung1, rung1_ds))
    grid_ds = None
    if reference_name is not None:
        if "carried_from" not in entries[-1]:
            grid_ds = next(ds for entry, ds in datasets if entry is entries[-1])
    elif rung1_ds is not None:
        grid_ds = rung1_ds
    if reference_name is not None and grid_ds is None:  # the reference carried: its heights
        y = np.asarray(previous["y"], dtype=float)
        near_wall = np.asarray(previous["near_wall"], dtype=bool)
        v_s = float(previous["V_s"])
    elif grid_ds is not None:
        y = grid_ds["y"].values.astype(float)
        near_wall = grid_ds["near_wall"].values.astype(bool)
        v_s = _stokes_velocity(grid_ds.attrs)
    else:
        config = load_config(case.config_path())
        box = config["geometry"]["box"]
        step = 1.0 / config["grid"]["cells_per_d"]
        y = (np.arange(round(box[1] / step)) + 0.5) * step
        near_wall = np.zeros_like(y, dtype=bool)
        v_s = float(config.derived["V_s"])
    if any("carried_from" in e for e in entries) and not np.array_equal(
            y, np.asarray(previous["y"], dtype=float)):
        raise BedloadError(f"{case.name}: a resolved run's profiles are carried from the "
                           "previous record on other heights than the reference's; give "
                           "--reproduction-runs with its profiles file")
    for entry, ds in datasets:
        entry["profiles"] = _profile_values(ds, y)
        interior = ~ds["near_wall"].values.astype(bool)
        entry["surface"] = metrics.surface_height(ds["y"].values, ds["phi"].values, interior)
    reference = entries[-1] if reference_name is not None else None
    fits = reference["fits"] if reference is not None else None
    rungs = rung0_entries(case, fits, reference_name, y) + [rung1] + entries
    for entry in rungs:
        if "q" in entry:
            entry["q/(V_s d)"] = entry["q"] / v_s
        if reference is not None and entry is not reference and "profiles" in entry:
            entry["errors"] = rung_errors(entry, reference, near_wall)
    return {
        "format": RECORD_FORMAT, "case": case.name, "title": case.title, "config": case.config,
        "paper": "Fry et al., Phys. Rev. Fluids 9, 024304 (2024)",
        "reference": reference["key"] if reference is not None else None,
        "reference_case": reference_name, "V_s": v_s, "hg": HG,
        "y": _list(y), "near_wall": [bool(v) for v in near_wall],
        "generated": time.strftime("%Y-%m-%d %H:%M:%S"),
        "rungs": rungs,
    }


def _stokes_velocity(attrs: Any) -> float:
    """V_s = (r − 1)|g| d²/(18 η_f) of a profiles file (the paper's velocity scale)."""
    grav = float(np.linalg.norm(np.asarray(attrs["g"], dtype=float)))
    return (float(attrs["density_ratio"]) - 1.0) * grav * float(attrs["d"]) ** 2 / (
        18.0 * float(attrs["eta_f"]))


def write_record(record: dict[str, Any], docs: Path) -> Path:
    """``docs/ladder/<case>.json``."""
    folder = docs / "ladder"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{record['case']}.json"
    path.write_text(json.dumps(record, indent=1, default=json_default) + "\n")
    return path
