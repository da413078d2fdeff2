"""The thin reading layer between run files and the upscaling.

Reads, through ``bedload.io.runfile.open_run`` (schema: docs/hdf5.md), what upscaling needs
and nothing else; it never re-runs the solver. Static datasets ``particles/diameter``,
``particles/mobile``, ``planes/y``; snapshot datasets ``particles/<name>`` and
``planes/<name>`` (times ``/snapshots/t``); time series ``/series/t``, ``/series/q``. A run
file without planes (DEM only) or without per-particle hydrodynamic arrays yields ``None`` for
those, and the fluid terms of the profiles are NaN; a run without particle datasets (pure
fluid) has no grains.

Conventions relied upon (the run-file contract):

* ``force_hydro`` is ∫_S σ·n dS with the full pressure (hydrostatic part included, eq. 6);
* ``stresslet`` is ∫_S (σ·n) ⊗ r dS, index order [force component, lever component];
* ``contact_moment`` is Σ_q f_c^{pq} ⊗ r^{pq} (force on p by q, lever from p's centre to the
  contact point), contacts with fixed grains and walls included;
* ``contacts/{pairs, force, branch}`` (optional): pair (i, j), j = −1 − w for wall w, the force
  on i, and the branch x_j − x_i (for a wall: from the centre to the contact point);
* ``planes/*`` are x-z plane means over the cells centred at the heights ``planes/y``;
* the pressure in ``planes/eps_p`` and in ``force_hydro`` is the full one. A solver of the
  dynamic pressure p = P − P_h (P_h = ρ_f g·(x − x_ref)) may say otherwise in ``/scales``,
  each independently: ``hydrostatic_in_pressure = False`` (then (1 − α) P_h is added back to
  ``eps_p``, x_ref = ``/scales/hydrostatic_reference``, default on the top wall) and
  ``buoyancy_in_force_hydro = False`` (then the buoyancy −ρ_f V_p g is added to
  ``force_hydro``; ``bedload.coupling`` writes its forces so, its DEM integrating the reduced
  gravity). The stresslet always holds the full pressure (``bedload.ibm`` adds −P_h(x_p) V_p I).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bedload.errors import RunFileError
from bedload.io.runfile import open_run
from bedload.upscaling.kernels import plane_weights

NO_GRID_CELLS_PER_D = 10  # output heights of a run without fluid grid: Δy = d/10 (Sec. II C)
PARTICLE_FIELDS = ("position", "velocity", "force_hydro", "stresslet", "contact_moment")
CONTACT_FIELDS = ("pairs", "force", "branch")
PLANE_FIELDS = ("eps", "eps_u", "eps_uu", "eps_p", "eps_tau")


@dataclass(frozen=True)
class Snapshot:
    """One snapshot's arrays; entries absent from the run file are ``None``."""

    time: float
    particles: dict[str, np.ndarray | None]
    planes: dict[str, np.ndarray] | None
    contacts: dict[str, np.ndarray] | None = None  # pairs (M, 2), force on i, branch (M, 3)


@dataclass(frozen=True)
class RunSource:
    """What upscaling reads from a run file, plus a snapshot reader."""

    path: Path
    rho_f: float
    eta_f: float
    density_ratio: float
    d: float
    g: np.ndarray
    shear_rate: float
    box: tuple[float, float, float]
    ny: int
    has_grid: bool
    times: np.ndarray
    diameter: np.ndarray
    mobile: np.ndarray
    y_planes: np.ndarray | None
    series: dict[str, np.ndarray] = field(default_factory=dict)
    y_plane_faces: np.ndarray | None = None
    """The planes' cell faces (``planes/y_faces``, ny + 1 heights) of a grid stretched in y;
    None: the planes are the centres of ny equal cells."""
    hydrostatic_reference: np.ndarray | None = None  # set when P_h must be added to eps_p
    add_buoyancy: bool = False  # force_hydro lacks the buoyancy −ρ_f V_p g

    @property
    def area(self) -> float:
        return self.box[0] * self.box[2]

    @property
    def rho_p(self) -> float:
        return self.density_ratio * self.rho_f

    @property
    def min_dy(self) -> float:
        """The smallest cell height of the run's grid (of the output heights without a grid)."""
        if self.y_plane_faces is not None:
            return float(np.min(np.diff(self.y_plane_faces)))
        return self.box[1] / self.ny

    def plane_weights(self, y: np.ndarray, hg: float) -> np.ndarray:
        """``kernels.plane_weights`` of this run's planes at the heights ``y``."""
        if self.y_planes is None:
            raise RunFileError(f"{self.path}: no planes to filter")
        return plane_weights(y, self.y_planes, hg, self.y_plane_faces)

    @contextmanager
    def reader(self) -> Iterator[Callable[[int], Snapshot]]:
        """``with src.reader() as read: snap = read(k)`` reads snapshot k."""
        with open_run(self.path) as run:
            names = set(run.snapshot_layout())
            if self.y_planes is not None:
                missing = [n for n in PLANE_FIELDS if f"planes/{n}" not in names]
                if missing:
                    raise RunFileError(f"{self.path}: planes/{missing[0]} missing")

            def read(k: int) -> Snapshot:
                raw = run.snapshot(k)
                parts = {n: _float(raw.get(f"particles/{n}")) for n in PARTICLE_FIELDS}
                if parts["position"] is None:  # a run without grains (pure fluid)
                    parts["position"] = parts["velocity"] = np.zeros((0, 3))
                planes = None
                if self.y_planes is not None:
                    planes = {n: _float(raw[f"planes/{n}"]) for n in PLANE_FIELDS}
                self._add_hydrostatics(parts, planes)
                contacts = None
                if all(f"contacts/{n}" in raw for n in CONTACT_FIELDS):
                    contacts = {n: np.asarray(raw[f"contacts/{n}"]) for n in CONTACT_FIELDS}
                return Snapshot(float(raw["t"]), parts, planes, contacts)  # type: ignore[arg-type]

            yield read


    def _add_hydrostatics(self, parts: dict[str, np.ndarray | None],
                          planes: dict[str, np.ndarray] | None) -> None:
        """Add P_h = ρ_f g·(x − x_ref) back to the planes and the buoyancy to the forces of a
        dynamic-pressure run, as its ``/scales`` flags say (module docstring)."""
        ref = self.hydrostatic_reference
        if ref is not None and planes is not None and self.y_planes is not None:
            y = self.y_planes
            centre = np.column_stack([np.full_like(y, 0.5 * self.box[0]), y,
                                      np.full_like(y, 0.5 * self.box[2])])
            p_h = self.rho_f * (centre - ref) @ self.g
            planes["eps_p"] = planes["eps_p"] + planes["eps"] * p_h
        if self.add_buoyancy and parts["force_hydro"] is not None:
            volume = np.pi / 6.0 * self.diameter**3
            parts["force_hydro"] = parts["force_hydro"] - self.rho_f * volume[:, None] * self.g


def _float(value: Any) -> np.ndarray | None:
    return None if value is None else np.asarray(value, dtype=np.float64)


def _get(group: Mapping[str, Any], name: str, where: str, path: Path, default: Any = None) -> Any:
    if name in group:
        return group[name]
    if default is None:
        raise RunFileError(f"{path}: {where} attribute {name!r} missing")
    return default


def open_source(path: str | Path) -> RunSource:
    """Read the metadata of a run file; snapshots are read later through ``reader()``."""
    path = Path(path)
    nan = float("nan")
    with open_run(path) as run:
        sc, geo, static = run.scales, run.geometry, run.static
        box = tuple(float(v) for v in np.ravel(_get(geo, "box", "/geometry", path)))
        if len(box) != 3:
            raise RunFileError(f"{path}: /geometry box must have 3 lengths")
        grains = "particles/position" in run.snapshot_layout()
        # a run without grains (pure fluid) need not carry grain scales
        grain_default = None if grains else nan
        if grains:
            for name in ("particles/diameter", "particles/mobile"):
                if name not in static:
                    raise RunFileError(f"{path}: {name} missing")
        elif "planes/y" not in static:
            raise RunFileError(f"{path}: neither particle nor plane snapshots: nothing to upscale")
        y_planes = static.get("planes/y")
        ny = int(geo.get("ny", 0) or 0)
        if ny <= 0 and float(geo.get("dx", 0.0) or 0.0) > 0.0:
            ny = int(round(box[1] / float(geo["dx"])))
        if ny <= 0 and y_planes is not None:
            ny = len(y_planes)
        grid = ny > 0
        if not grid:  # DEM only: no fluid grid; heights every d/NO_GRID_CELLS_PER_D
            ny = max(1, math.ceil(box[1] * NO_GRID_CELLS_PER_D / float(_get(sc, "d", "/scales",
                                                                           path, nan))))
        eta_f = float(_get(sc, "eta_f", "/scales", path, nan))
        return RunSource(
            path=path,
            rho_f=float(_get(sc, "rho_f", "/scales", path)),
            eta_f=eta_f if eta_f > 0 else nan,  # a dry run has no fluid viscosity
            density_ratio=float(_get(sc, "density_ratio", "/scales", path, grain_default)),
            d=float(_get(sc, "d", "/scales", path, grain_default)),
            g=np.asarray(_get(sc, "g", "/scales", path), dtype=np.float64).reshape(3),
            shear_rate=float(_get(sc, "shear_rate", "/scales", path, nan)),
            box=box,  # type: ignore[arg-type]
            ny=ny,
            has_grid=grid,
            times=np.asarray(run.snapshot_times, dtype=np.float64),
            diameter=np.asarray(static.get("particles/diameter", []), dtype=np.float64),
            mobile=np.asarray(static.get("particles/mobile", []), dtype=np.int8).astype(bool),
            y_planes=None if y_planes is None else np.asarray(y_planes, dtype=np.float64),
            y_plane_faces=None if static.get("planes/y_faces") is None
            else np.asarray(static["planes/y_faces"], dtype=np.float64),
            series={k: np.asarray(v, dtype=np.float64) for k, v in run.series.items()},
            hydrostatic_reference=None if bool(sc.get("hydrostatic_in_pressure", True))
            else np.asarray(sc.get("hydrostatic_reference", (0.0, box[1], 0.0)),
                            dtype=np.float64).reshape(3),
            add_buoyancy=not bool(sc.get("buoyancy_in_force_hydro", True)),
        )
