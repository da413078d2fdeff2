"""Validation cases of the fluid solver against closed-form solutions (docs/fluid.md).

Every reference below is an analytic formula written here independently of the solver; the
tolerances were fixed before the comparisons: observed orders of a second-order scheme within
±0.1 of 2, divergence after every projection below 1e-10 U/Δx, a bit-exact restart.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numba
import numpy as np

from bedload.bench.fluid import reference_model
from bedload.fluid.model import FluidModel
from bedload.grid import Grid
from bedload.io.checkpoint import load_checkpoint, save_checkpoint
from bedload.validation import Record, compare, validation_case

ZERO3 = (0.0, 0.0, 0.0)
ORDER_TOL = 0.1
DIV_TOL = 1e-10


@contextlib.contextmanager
def one_thread() -> Iterator[None]:
    """Run small validation grids on one numba thread: a parallel region on a grid of a few
    thousand cells costs more than it saves, and far more when the other core is busy."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def observed_orders(resolutions: Sequence[int], errors: Sequence[float]) -> list[float]:
    """log(e_coarse/e_fine)/log(n_fine/n_coarse) for each successive pair."""
    return [
        math.log(errors[i] / errors[i + 1]) / math.log(resolutions[i + 1] / resolutions[i])
        for i in range(len(errors) - 1)
    ]


def advance(model: FluidModel, t_end: float, dt: float | None = None) -> float:
    """Advance to ``t_end`` through the substep API; return max |∇·u| Δx after any projection."""
    worst = 0.0
    while model.time < t_end * (1 - 1e-12):
        step = min(dt if dt is not None else model.stable_dt(), t_end - model.time)
        model.begin_step()
        for k in range(3):
            rhs = model.explicit_rhs(k, step)
            model.project(model.viscous_solve(rhs, k, step), k, step)
            worst = max(worst, float(np.max(np.abs(model.divergence()))) * model.grid.dx)
        model.end_step(step)
    return worst


def max_error(model: FluidModel, exact: Sequence[Callable], component: int | None = None) -> float:
    """max over the unknowns of |u_c − exact_c(x, y, z)| (all components, or one)."""
    g, worst = model.grid, 0.0
    for c in range(3) if component is None else (component,):
        x, y, z = g.mesh(c)
        ref = np.broadcast_to(exact[c](x, y, z), g.shape)
        inner = g.interior_slices(c)
        worst = max(worst, float(np.max(np.abs(model.velocity[c][inner] - ref[inner]))))
    return worst


def order_records(case, quantity, resolutions, errors, source, walls, parameters) -> list[Record]:
    """Observed orders of successive pairs; ``walls`` are the wall times of the runs at each
    resolution (the speed–accuracy chart plots ``errors`` against them)."""
    out = []
    for (n0, n1), order in zip(zip(resolutions, resolutions[1:], strict=False), observed_orders(resolutions, errors), strict=True):
        out.append(compare(
            case, f"{quantity} order {n0}->{n1}", "order", order, 2.0, ORDER_TOL, source,
            resolution=n1, wall_s=walls[resolutions.index(n1)],
            parameters={**parameters, "errors": list(errors), "resolutions": list(resolutions),
                        "walls": list(walls)},
        ))
    return out


def timed(func: Callable, *args) -> tuple[Any, float]:
    """(func(*args), its wall time in s)."""
    start = time.perf_counter()
    result = func(*args)
    return result, time.perf_counter() - start


def divergence_record(case: str, value_dx: float, speed: float, resolution, wall: float) -> Record:
    return compare(
        case, "max |div u| after each projection [U/dx]", "bound", value_dx / speed, 0.0, DIV_TOL,
        "exact discrete projection (direct Poisson solve)", resolution=resolution, wall_s=wall,
    )


# ----------------------------------------------------------------------------- Taylor–Green
TG_NU, TG_T = 0.1, 1.0
TG_SOURCE = "Taylor & Green (1937): u = sin x cos y e^{-2νt}, v = -cos x sin y e^{-2νt}"


def _taylor_green(n: int, scheme: str, cfl: float = 0.2) -> FluidModel:
    grid = Grid((n, n, 1), 2 * math.pi / n, (True, True, True))
    model = FluidModel(grid, TG_NU, scheme=scheme, cfl=cfl)
    model.set_velocity(_tg_exact(0.0))
    return model


def _tg_exact(t: float) -> list[Callable]:
    decay = math.exp(-2 * TG_NU * t)
    return [
        lambda x, y, z: np.sin(x) * np.cos(y) * decay,
        lambda x, y, z: -np.cos(x) * np.sin(y) * decay,
        lambda x, y, z: 0.0 * x,
    ]


@validation_case(
    "fluid_taylor_green",
    title="Taylor–Green vortex decay: spatial and temporal order, divergence",
    reference_source=TG_SOURCE,
    tolerance_note="observed orders within ±0.1 of 2 (spatial) and ±0.2 of 2 (temporal, Crank–Nicolson); "
    "divergence after each projection < 1e-10 U/Δx",
    config="configs/validation/fluid_taylor_green.toml",
    topic="fluid",
    quick={"grids": [16, 32, 64], "time_steps": [10, 20, 40]},
    full={"grids": [16, 32, 64, 128], "time_steps": [10, 20, 40, 80]},
)
def taylor_green(form: Mapping[str, Any]) -> list[Record]:
    with one_thread():
        return _taylor_green_records(form)


def _taylor_green_records(form: Mapping[str, Any]) -> list[Record]:
    case = "fluid_taylor_green"
    grids = form["grids"]
    records, errors, walls, worst_div = [], [], [], 0.0
    advance(_taylor_green(grids[0], "all"), TG_T)  # untimed warm-up: numba loading is no run's cost
    for n in grids:
        start = time.perf_counter()
        model = _taylor_green(n, "all")
        worst_div = max(worst_div, advance(model, TG_T))
        errors.append(max_error(model, _tg_exact(model.time)))
        walls.append(time.perf_counter() - start)
    records += order_records(case, "max velocity error (space)", grids, errors, TG_SOURCE, walls,
                             {"nu": TG_NU, "t": TG_T, "cfl": 0.2, "viscous": "all"})
    records.append(divergence_record(case, worst_div, 1.0, grids[-1], sum(walls)))
    # Temporal order at a fixed grid against the same grid's solution with a 16x smaller step.
    steps = form["time_steps"]
    start = time.perf_counter()
    fine = _taylor_green(32, "all")
    advance(fine, TG_T, TG_T / (16 * steps[-1]))
    t_err = []
    for m in steps:
        model = _taylor_green(32, "all")
        advance(model, TG_T, TG_T / m)
        t_err.append(max(float(np.max(np.abs(a - b))) for a, b in zip(model.velocity, fine.velocity, strict=True)))
    wall = time.perf_counter() - start
    for (m0, m1), order in zip(zip(steps, steps[1:], strict=False), observed_orders(steps, t_err), strict=True):
        records.append(compare(
            case, f"max velocity error (time) order {m0}->{m1} steps", "order", order, 2.0, 0.2,
            "Crank–Nicolson/RK3 is second order in time", resolution=32, wall_s=wall,
            parameters={"errors": t_err, "steps": steps, "grid": 32},
        ))
    return records


# ----------------------------------------------------------------------------- Stokes modes
MODE_SOURCE = ("exact decay of a mode of the discrete Laplacian: w = A sin(2πx/L) sin(πy/H) and "
               "u = A sin(πy/H) sin(2πz/L) keep u·∇u = 0 and decay as exp(−νλt), λ the eigenvalue "
               "of the second differences (4 sin²(πΔx/L) + 4 sin²(πΔx/2H))/Δx²")
MODE_CELLS = (16, 16, 8)
MODE_T = 0.05
FACTORED_RATIO = 2.0
"""Largest allowed error of the factorised scheme over the unfactorised Crank–Nicolson's at the
same Δt: the factorisation may not dominate the scheme's own time error."""


def _mode_error(scheme: str, component: int, viscous_number: float) -> float:
    """Max error over the unknowns, relative to the amplitude, of the mode carried by
    ``component`` (2: w(x, y); 0: u(y, z)) at ν t/H² = ``MODE_T`` H²-scaled, stepped at
    ν Δt/Δx² = ``viscous_number``."""
    dx, nu, amplitude = 1.0 / MODE_CELLS[1], 1.0, 1e-3
    grid = Grid(MODE_CELLS, dx, (True, False, True), ((ZERO3, ZERO3), (ZERO3, ZERO3), (ZERO3, ZERO3)))
    lx, h, lz = (n * dx for n in MODE_CELLS)
    along = lx if component == 2 else lz

    def mode(x, y, z):
        return amplitude * np.sin(2 * np.pi * (x / lx if component == 2 else z / lz)) * np.sin(np.pi * y / h)

    model = FluidModel(grid, nu, 1.0, scheme=scheme, cfl=1e9)
    zero = lambda x, y, z: 0.0 * x  # noqa: E731
    model.set_velocity([mode if c == component else zero for c in range(3)])
    steps = max(1, round(MODE_T / (viscous_number * dx * dx / nu)))
    advance(model, MODE_T, MODE_T / steps)
    lam = (4 * math.sin(math.pi * dx / along) ** 2 + 4 * math.sin(math.pi * dx / (2 * h)) ** 2) / dx**2
    decay = math.exp(-nu * lam * model.time)
    exact = [zero] * 3
    exact[component] = lambda x, y, z: decay * mode(x, y, z)
    return max_error(model, exact, component) / amplitude


def _factored_records(form: Mapping[str, Any]) -> list[Record]:
    case = "fluid_factored_stokes_modes"
    numbers = form["viscous_numbers"]
    records = []
    for component, name in ((2, "w(x, y)"), (0, "u(y, z)")):
        start = time.perf_counter()
        factored = [_mode_error("factored", component, r) for r in numbers]
        unfactored = [_mode_error("all", component, r) for r in numbers]
        wall = time.perf_counter() - start
        refinements = [round(numbers[0] / r) for r in numbers]  # Δt halves: 1, 2, 4, ...
        for (m0, m1), order in zip(zip(refinements, refinements[1:], strict=False),
                                   observed_orders(refinements, factored), strict=True):
            records.append(compare(
                case, f"{name} factored, time order nu dt/dx^2 {numbers[0] / m0:g}->{numbers[0] / m1:g}",
                "order", order, 2.0, 0.2, MODE_SOURCE, resolution=MODE_CELLS[1], wall_s=wall,
                parameters={"errors": factored, "viscous_numbers": list(numbers)}))
        for r, ef, ea in zip(numbers, factored, unfactored, strict=True):
            records.append(compare(
                case, f"{name} error factored / unfactored at nu dt/dx^2 = {r:g}", "bound", ef / ea,
                0.0, FACTORED_RATIO, MODE_SOURCE, resolution=MODE_CELLS[1], wall_s=wall,
                parameters={"factored": ef, "unfactored": ea, "viscous_number": r}))
    return records


@validation_case(
    "fluid_factored_stokes_modes",
    title="Factorised Crank–Nicolson: decay of Stokes modes across two implicit directions",
    reference_source=MODE_SOURCE,
    tolerance_note=f"temporal order within ±0.2 of 2; error at most {FACTORED_RATIO:g}× that of the "
    "unfactorised Crank–Nicolson (fluid.viscous = all) at the same Δt",
    topic="fluid",
    quick={"viscous_numbers": [1.0, 0.5, 0.25]},
    full={"viscous_numbers": [4.0, 2.0, 1.0, 0.5, 0.25, 0.125]},
)
def factored_stokes_modes(form: Mapping[str, Any]) -> list[Record]:
    with one_thread():
        return _factored_records(form)


# ----------------------------------------------------------------------------- Couette
COUETTE_SOURCE = "series solution u = U y/H − (2U/π) Σ (−1)^{n+1}/n sin(nπy/H) exp(−n²π²νt/H²)"


def couette_exact(y: np.ndarray, t: float, speed: float, height: float, nu: float, terms: int = 400) -> np.ndarray:
    n = np.arange(1, terms + 1)[:, None]
    series = ((-1.0) ** (n + 1) / n * np.sin(n * np.pi * y / height) * np.exp(-(n * np.pi) ** 2 * nu * t / height**2)).sum(axis=0)
    return speed * y / height - 2 * speed / np.pi * series


def _couette_errors(cells: int, times: Sequence[float]) -> list[float]:
    """Start-up Couette (H = 1, ν = 1, U = 1) from rest; max |u − u_exact| at each νt/H²."""
    dx = 1.0 / cells
    grid = Grid((2, cells, 2), dx, (True, False, True), ((ZERO3, ZERO3), (ZERO3, (1.0, 0.0, 0.0)), (ZERO3, ZERO3)))
    model = FluidModel(grid, 1.0, scheme="y", dt_max=0.2 * dx * dx)
    y = grid.coordinates(0, 1)[1 : cells + 1]
    out = []
    for t in times:
        advance(model, t)
        out.append(float(np.max(np.abs(model.velocity[0][1:3, 1 : cells + 1, 1:3] - couette_exact(y, model.time, 1.0, 1.0, 1.0)[None, :, None]))))
    return out


@validation_case(
    "fluid_couette_startup",
    title="Start-up of plane Couette flow against the analytic series",
    reference_source=COUETTE_SOURCE,
    tolerance_note="max error < 1e-3 U at νt/H² in {0.1, 0.2, 0.5} with 20 cells across H and at "
    "νt/H² = 0.01 with 80 cells; observed order at νt/H² = 0.01 within ±0.1 of 2",
    config="configs/validation/fluid_couette.toml",
    topic="fluid",
    quick={"cells": [20, 40, 80]},
    full={"cells": [20, 40, 80, 160]},
)
def couette_startup(form: Mapping[str, Any]) -> list[Record]:
    with one_thread():
        return _couette_startup_records(form)


def _couette_startup_records(form: Mapping[str, Any]) -> list[Record]:
    case = "fluid_couette_startup"
    start = time.perf_counter()
    late = (0.1, 0.2, 0.5)
    err20 = _couette_errors(20, (0.01, *late))
    wall = time.perf_counter() - start
    records = [compare(
        case, "max |u - u_exact|/U, 20 cells, nu t/H^2 >= 0.1", "bound", max(err20[1:]), 0.0, 1e-3,
        COUETTE_SOURCE, resolution=20, wall_s=wall,
        parameters={"times": list(late), "errors": err20[1:], "error_at_0.01": err20[0]},
    )]
    cells = form["cells"]
    runs = [timed(_couette_errors, n, (0.01,)) for n in cells]
    early, walls = [r[0][0] for r in runs], [r[1] for r in runs]
    records.append(compare(
        case, "max |u - u_exact|/U, 80 cells, nu t/H^2 = 0.01", "bound", early[2], 0.0, 1e-3,
        COUETTE_SOURCE, resolution=80, wall_s=walls[2],
    ))
    records += order_records(case, "max error at nu t/H^2 = 0.01", cells, early, COUETTE_SOURCE, walls, {"t": 0.01})
    return records


# ----------------------------------------------------------------------------- Poiseuille
POISEUILLE_SOURCE = "u = G y (H − y)/(2ν); discrete solution with mirror ghosts u + GΔy²/(8ν)"


def _poiseuille(cells: int) -> tuple[FluidModel, float]:
    """Steady body-force Poiseuille flow, H = 1, ν = 1, G = 8 (u_max = 1), started from rest."""
    dx = 1.0 / cells
    grid = Grid((2, cells, 2), dx, (True, False, True))
    model = FluidModel(grid, 1.0, scheme="y", body_force=(8.0, 0.0, 0.0), dt_max=0.25 * dx)
    worst = advance(model, 4.0)
    return model, worst


@validation_case(
    "fluid_poiseuille",
    title="Steady body-force-driven Poiseuille flow: order and the exact discrete solution",
    reference_source=POISEUILLE_SOURCE,
    tolerance_note="observed order within ±0.1 of 2; agreement with u_exact + GΔy²/(8ν) to 1e-11 u_max "
    "(round-off); divergence < 1e-10 U/Δx",
    config="configs/validation/fluid_poiseuille.toml",
    topic="fluid",
    quick={"cells": [8, 16, 32]},
    full={"cells": [8, 16, 32, 64]},
)
def poiseuille(form: Mapping[str, Any]) -> list[Record]:
    with one_thread():
        return _poiseuille_records(form)


def _poiseuille_records(form: Mapping[str, Any]) -> list[Record]:
    case = "fluid_poiseuille"
    cells = form["cells"]
    errors, discrete, walls, worst = [], [], [], 0.0
    _poiseuille(cells[0])  # untimed warm-up: numba loading is no run's cost
    for n in cells:
        (model, div), wall = timed(_poiseuille, n)
        walls.append(wall)
        worst = max(worst, div)
        dy = 1.0 / n
        exact = [lambda x, y, z: 4.0 * y * (1.0 - y) + 0.0 * x, lambda x, y, z: 0.0 * x, lambda x, y, z: 0.0 * x]
        shifted = [lambda x, y, z, d=dy: 4.0 * y * (1.0 - y) + 8.0 * d * d / 8.0 + 0.0 * x, exact[1], exact[2]]
        errors.append(max_error(model, exact))
        discrete.append(max_error(model, shifted))
    records = order_records(case, "max velocity error", cells, errors, POISEUILLE_SOURCE, walls, {"closure": "mirror ghost"})
    records.append(compare(
        case, "max |u - (u_exact + G dy^2/(8 nu))|/u_max (mirror ghost walls)", "bound", max(discrete), 0.0, 1e-11,
        POISEUILLE_SOURCE, resolution=cells[-1], wall_s=sum(walls), parameters={"per_grid": discrete},
    ))
    records.append(divergence_record(case, worst, 1.0, cells[-1], sum(walls)))
    return records


# ----------------------------------------------------------------------------- closed box (MMS)
MMS_NU = 1.0
MMS_SOURCE = (
    "manufactured steady solution in the closed unit box: u = sin²(πx) sin(2πy) sin(πz), "
    "v = −sin(2πx) sin²(πy) sin(πz), w = 0, p = cos(πx) cos(πy) cos(πz), forced by f = (u·∇)u − ν∇²u + ∇p"
)


def _mms_fields():
    pi = math.pi
    a, da, dda = (lambda s: np.sin(pi * s) ** 2), (lambda s: pi * np.sin(2 * pi * s)), (lambda s: 2 * pi**2 * np.cos(2 * pi * s))
    b, db, ddb = (lambda s: np.sin(2 * pi * s)), (lambda s: 2 * pi * np.cos(2 * pi * s)), (lambda s: -4 * pi**2 * np.sin(2 * pi * s))
    g, ddg = (lambda s: np.sin(pi * s)), (lambda s: -(pi**2) * np.sin(pi * s))

    def u(x, y, z):
        return a(x) * b(y) * g(z)

    def v(x, y, z):
        return -b(x) * a(y) * g(z)

    def force_u(x, y, z):
        adv = u(x, y, z) * da(x) * b(y) * g(z) + v(x, y, z) * a(x) * db(y) * g(z)
        lap = dda(x) * b(y) * g(z) + a(x) * ddb(y) * g(z) + a(x) * b(y) * ddg(z)
        return adv - MMS_NU * lap - pi * np.sin(pi * x) * np.cos(pi * y) * np.cos(pi * z)

    def force_v(x, y, z):
        adv = -u(x, y, z) * db(x) * a(y) * g(z) - v(x, y, z) * b(x) * da(y) * g(z)
        lap = -(ddb(x) * a(y) * g(z) + b(x) * dda(y) * g(z) + b(x) * a(y) * ddg(z))
        return adv - MMS_NU * lap - pi * np.cos(pi * x) * np.sin(pi * y) * np.cos(pi * z)

    def force_w(x, y, z):
        return -pi * np.cos(pi * x) * np.cos(pi * y) * np.sin(pi * z)

    return (u, v, lambda x, y, z: 0.0 * x), (force_u, force_v, force_w)


def _mms_box(n: int) -> tuple[FluidModel, float, float]:
    grid = Grid((n, n, n), 1.0 / n, (False, False, False))
    velocity, forces = _mms_fields()
    arrays = [np.broadcast_to(f(*grid.mesh(c)), grid.shape).copy() for c, f in enumerate(forces)]
    model = FluidModel(grid, MMS_NU, scheme="all", cfl=0.5, dt_max=0.02, body_force_hook=lambda m, t: arrays)
    worst = advance(model, 2.0)
    return model, max_error(model, velocity), worst


@validation_case(
    "fluid_box_manufactured",
    title="Closed box, walls on every side: manufactured steady solution",
    reference_source=MMS_SOURCE,
    tolerance_note="observed order within ±0.1 of 2; divergence < 1e-10 U/Δx",
    config="configs/validation/fluid_cavity.toml",
    topic="fluid",
    quick={"cells": [8, 16]},
    full={"cells": [8, 16, 32]},
)
def box_manufactured(form: Mapping[str, Any]) -> list[Record]:
    with one_thread():
        return _box_manufactured_records(form)


def _box_manufactured_records(form: Mapping[str, Any]) -> list[Record]:
    case = "fluid_box_manufactured"
    cells = form["cells"]
    errors, walls, worst = [], [], 0.0
    _mms_box(cells[0])  # untimed warm-up: numba loading is no run's cost
    for n in cells:
        (_, err, div), wall = timed(_mms_box, n)
        errors.append(err)
        walls.append(wall)
        worst = max(worst, div)
    records = order_records(case, "max velocity error", cells, errors, MMS_SOURCE, walls, {"nu": MMS_NU})
    records.append(divergence_record(case, worst, 1.0, cells[-1], sum(walls)))
    return records


# ----------------------------------------------------------------------------- restart
@validation_case(
    "fluid_restart",
    title="Exact restart: N steps = N/2 steps + state/load_state + N/2 steps, bit for bit",
    reference_source="identity (deterministic solver)",
    tolerance_note="max |difference| = 0 exactly",
    topic="fluid",
    quick={"cells": [8, 40, 8], "steps": 10},
    full={"cells": [40, 200, 40], "steps": 20},
)
def restart(form: Mapping[str, Any]) -> list[Record]:
    with one_thread():
        return _restart_records(form)


def _restart_records(form: Mapping[str, Any]) -> list[Record]:
    case = "fluid_restart"
    cells, steps = tuple(form["cells"]), form["steps"]
    start = time.perf_counter()
    records = []
    for scheme in ("y", "all"):
        one = reference_model(1.0, 1, scheme, cells)
        for _ in range(steps):
            one.time_step(one.stable_dt())
        first = reference_model(1.0, 1, scheme, cells)
        for _ in range(steps // 2):
            first.time_step(first.stable_dt())
        state = _round_trip(first.state())
        second = reference_model(1.0, 1, scheme, cells)
        second.load_state(state)
        for _ in range(steps - steps // 2):
            second.time_step(second.stable_dt())
        diff = max(float(np.max(np.abs(a - b))) for a, b in zip([*one.velocity, one.pressure], [*second.velocity, second.pressure], strict=True))
        same_time = one.time == second.time and one.iteration == second.iteration
        records.append(compare(
            case, f"max |difference| after restart (viscous = {scheme})", "bound", diff if same_time else math.inf, 0.0, 0.0,
            "bit-for-bit identity", resolution=list(cells), wall_s=time.perf_counter() - start,
            parameters={"steps": steps, "via": "bedload.io.checkpoint file"},
        ))
    return records


def _round_trip(state: dict) -> dict:
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fluid.checkpoint.h5"
        save_checkpoint(path, {"model": state})
        return load_checkpoint(path)["model"]
