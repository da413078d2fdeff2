"""Verification of the soft-sphere DEM (paper Sec. II B; docs/dem.md): collisions, friction,
integrator order, the settled bed and exact restart.

References are closed forms or independent integrations (``bedload.dem.reference``), never the
code under test. Tolerances were fixed from the measured convergence (docs/dem.md).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from bedload import build_simulation, load_config
from bedload.dem import packing, reference, setups
from bedload.dem._kernels import FREE
from bedload.dem.contacts import ContactLaw
from bedload.io.checkpoint import load_checkpoint, save_checkpoint
from bedload.validation import Record, compare, validation_case

PAPER = "Fry et al. 2024, Sec. II B"
ROOT = Path(__file__).resolve().parents[4]


def _momentum(system) -> np.ndarray:
    p = system.particles
    return np.sum(p.mass[:, None] * p.velocity, axis=0)


def _angular_momentum(system) -> np.ndarray:
    p = system.particles
    orbital = np.cross(p.position, p.mass[:, None] * p.velocity)
    return np.sum(orbital + p.inertia[:, None] * p.omega, axis=0)


@validation_case(
    "dem_head_on",
    title="Binary head-on collisions (grain-grain, grain-fixed grain, grain-wall): "
    "restitution and contact time",
    reference_source="k_n, c_n of the linear spring-dashpot give e and t_col exactly "
    "(damped oscillator, " + PAPER + ")",
    tolerance_note="e within 0.5 %, t_col within 1 %; linear momentum to 1e-13",
    topic="dem",
    quick={"speeds": [0.1, 1.0]},
    full={"speeds": [0.01, 0.1, 1.0, 10.0]},
)
def run_head_on(form: Mapping[str, Any]) -> list[Record]:
    speeds = form["speeds"]
    law = ContactLaw(restitution=0.7, t_col=1e-3, kt_ratio=0.2857, friction=0.25)
    out = []
    pairs = [("grain-grain equal", 1.0, 1.0, False), ("grain-grain unequal", 1.0, 0.5, False),
             ("grain-grain 5% apart", 1.05, 0.95, False), ("grain-fixed grain", 1.0, 1.0, True),
             ("grain-wall", 1.0, None, False)]
    for label, d1, d2, fixed in pairs:
        for v in speeds:
            if d2 is None:
                system = setups.grain_wall(d1, v, law)
            else:
                system = setups.grain_grain(d1, d2, v, law, fixed_target=fixed)
            p0 = _momentum(system)
            t, overlap = setups.overlap_history(system, setups.collision_steps(system, v))
            vel = system.particles.velocity
            e = vel[0, 1] / v if d2 is None else (vel[1, 0] - vel[0, 0]) / v
            params = {"pair": label, "speed": v, "steps_per_contact": 50}
            out.append(compare("dem_head_on", f"restitution ({label}, v={v:g})", "relative", e,
                               law.restitution, 0.005, "e of the contact law", parameters=params))
            out.append(compare("dem_head_on", f"contact time ({label}, v={v:g})", "relative",
                               setups.contact_duration(t, overlap), law.t_col, 0.01,
                               "t_col of the contact law", parameters=params))
            if d2 is not None and not fixed:
                scale = float(system.particles.mass[0]) * v
                err = float(np.max(np.abs(_momentum(system) - p0))) / scale
                out.append(compare("dem_head_on", f"momentum error ({label}, v={v:g})", "bound",
                                   err, 0.0, 1e-13, "conservation (round-off)",
                                   parameters=params))
    return out


def _elastic_restitution(steps_per_contact: float, d2: float = 1.0, speed: float = 1.0) -> float:
    law = ContactLaw(restitution=1.0, t_col=1e-3, kt_ratio=0.2857, friction=0.0)
    system = setups.grain_grain(1.0, d2, speed, law, gap=3.7e-4, steps_per_contact=steps_per_contact)
    system.run_steps(setups.collision_steps(system, speed, gap=3.7e-4))
    vel = system.particles.velocity
    return float(vel[1, 0] - vel[0, 0]) / speed


@validation_case(
    "dem_elastic",
    title="Elastic frictionless collisions: energy error per collision and its order",
    reference_source="e = 1, mu = 0: kinetic energy is conserved exactly by the ODE",
    tolerance_note="|e_num - 1| <= 1e-5 at t_col/50 for every pair and speed; observed "
    "order of the energy error at least the scheme's global order 3 (range 2.7-6)",
    topic="dem",
    quick={"steps_per_contact": [25, 50, 100, 200], "speeds": [0.1, 10.0], "d2": [1.0, 0.5]},
    full={"steps_per_contact": [25, 50, 100, 200], "speeds": [0.01, 0.1, 1.0, 10.0],
          "d2": [1.0, 0.5]},
)
def run_elastic(form: Mapping[str, Any]) -> list[Record]:
    spcs = form["steps_per_contact"]
    out = []
    for d2 in form["d2"]:
        for speed in form["speeds"]:
            e = _elastic_restitution(50, d2, speed)
            out.append(compare("dem_elastic", f"|e_num - 1| at t_col/50 (1:{d2:g}, v={speed:g})",
                               "bound", abs(e - 1.0), 0.0, 1e-5, "energy conservation",
                               resolution=50, parameters={"d2": d2, "speed": speed}))
    energy = {spc: abs(1.0 - _elastic_restitution(spc) ** 2) for spc in spcs}
    for spc in spcs:
        out.append(compare("dem_elastic", f"energy error per collision, t_col/dt = {spc}", "bound",
                           energy[spc], 0.0, 1e-3, "energy conservation", resolution=spc,
                           parameters={"steps_per_contact": spc}))
    slope = np.polyfit(np.log(spcs), np.log([energy[s] for s in spcs]), 1)[0]
    out.append(compare("dem_elastic", "observed order of the energy error", "range", -slope,
                       [2.7, 6.0], None, "Gear 4-value scheme, global order 3",
                       parameters={"steps_per_contact": spcs}))
    return out


@validation_case(
    "dem_oblique",
    title="Oblique sphere-wall impacts: gross sliding and sticking/micro-slip",
    reference_source="rigid Coulomb impact (gross sliding); independent fine-step integration "
    "of the same contact law (all angles; cf. Di Renzo & Di Maio 2004, Chung & Ooi 2011)",
    tolerance_note="gross sliding: 0.5 % of the impulse-based change against the rigid solution "
    "with the compressive normal impulse, 2 % against (1+e) v_n (the tensile dashpot phase "
    "adds 1.1 % friction impulse at e = 0.7); all angles: 2e-3 |v| against the fine integration",
    config="configs/validation/dem_collision.toml",
    topic="dem",
    quick={"angles_deg": [10, 30, 50, 70, 85]},
    full={"angles_deg": [5, 10, 20, 30, 40, 50, 60, 70, 80, 85]},
)
def run_oblique(form: Mapping[str, Any]) -> list[Record]:
    angles = form["angles_deg"]
    law = ContactLaw(restitution=0.7, t_col=1e-3, kt_ratio=0.2857, friction=0.25)
    rad = np.radians(angles)
    v_n, v_t = np.cos(rad), np.sin(rad)
    fine_vt, fine_spin = reference.sphere_wall_fine(v_t, v_n, law.restitution, law.t_col,
                                                    law.kt_ratio, law.friction)
    j_plus = reference.compressive_impulse(law.restitution)
    # rigid gross-sliding threshold tan(angle) > (7/2) mu J+/v_n; the tangential spring lets a
    # contact re-stick above it, so the rigid solution is compared from twice that angle on
    threshold = 3.5 * law.friction * j_plus
    out = []
    for k, angle in enumerate(angles):
        system = setups.grain_wall(1.0, v_n[k], law, tangential_speed=v_t[k])
        system.run_steps(setups.collision_steps(system, v_n[k]))
        p = system.particles
        vt, spin = float(p.velocity[0, 0]), float(p.radius[0] * p.omega[0, 2])
        params = {"angle_deg": angle}
        for name, value, ref in (("v_t'", vt, fine_vt[k]), ("R w'", spin, fine_spin[k])):
            out.append(compare("dem_oblique", f"{name} - fine integration, {angle} deg", "bound",
                               abs(value - ref), 0.0, 2e-3, "independent fine-step integration",
                               parameters=params))
        if math.tan(rad[k]) > 2.0 * threshold:
            for label, impulse, tol in (("compressive impulse", j_plus, 0.005),
                                        ("(1+e) v_n", None, 0.02)):
                ref_vt, ref_spin = reference.rigid_coulomb_sphere_wall(
                    v_t[k], v_n[k], law.restitution, law.friction, impulse)
                out.append(compare("dem_oblique", f"gross sliding dv_t, rigid Coulomb with {label}, "
                                   f"{angle} deg", "relative", v_t[k] - vt, v_t[k] - ref_vt, tol,
                                   "rigid Coulomb impact", parameters=params))
                out.append(compare("dem_oblique", f"gross sliding spin, rigid Coulomb with {label}, "
                                   f"{angle} deg", "relative", spin, ref_spin, tol,
                                   "rigid Coulomb impact", parameters=params))
    return out


@validation_case(
    "dem_momentum",
    title="Linear and angular momentum in frictional oblique grain-grain collisions",
    reference_source="Newton's third law with a common contact point (exact conservation)",
    tolerance_note="linear momentum to 1e-13 (round-off); angular momentum (spin + orbital, "
    "non-periodic) to 1e-6 |L|: the Gear scheme conserves it to its truncation error only",
    topic="dem",
    quick={"angles_deg": [20, 60]},
    full={"angles_deg": [10, 20, 40, 60, 80]},
)
def run_momentum(form: Mapping[str, Any]) -> list[Record]:
    angles = form["angles_deg"]
    law = ContactLaw(restitution=0.7, t_col=1e-3, kt_ratio=0.2857, friction=0.25)
    out = []
    for angle in angles:
        system = setups.grain_grain(1.0, 0.8, 1.0, law, angle_deg=angle, spin=(3.0, -1.0))
        p0, l0 = _momentum(system), _angular_momentum(system)
        system.run_steps(setups.collision_steps(system, math.cos(math.radians(angle))))
        scale_p = float(system.particles.mass[0])
        scale_l = float(np.linalg.norm(l0)) + float(system.particles.mass[0]) * 0.5
        params = {"angle_deg": angle}
        out.append(compare("dem_momentum", f"linear momentum error, {angle} deg", "bound",
                           float(np.max(np.abs(_momentum(system) - p0))) / scale_p, 0.0, 1e-13,
                           "conservation", parameters=params))
        out.append(compare("dem_momentum", f"angular momentum error, {angle} deg", "bound",
                           float(np.max(np.abs(_angular_momentum(system) - l0))) / scale_l, 0.0,
                           1e-6, "conservation", parameters=params))
    return out


@validation_case(
    "dem_rolling",
    title="Sphere launched sliding on a plane reaches rolling",
    reference_source="rigid-body Coulomb friction: t = 2 v0 / (7 mu g), v = 5/7 v0",
    tolerance_note="0.5 % on the time-averaged final velocity and on the spin-up time "
    "(the undamped tangential spring oscillates about the rolling state)",
    topic="dem",
    quick={"t_col": 1e-2},
    full={"t_col": 1e-3},
)
def run_rolling(form: Mapping[str, Any]) -> list[Record]:
    t_col = form["t_col"]
    law = ContactLaw(restitution=0.7, t_col=t_col, kt_ratio=0.2857, friction=0.25)
    speed, gravity = 1.0, 1.0
    t_roll, v_roll = reference.sliding_to_rolling(speed, law.friction, gravity)
    system = setups.grain_on_plane(1.0, speed, law, gravity)
    p = system.particles
    chunk = max(1, int(round(0.01 * t_roll / system.dt_dem)))
    times, slip, vel = [], [], []
    while system.time < 2.0 * t_roll:
        system.run_steps(chunk)
        times.append(system.time)
        slip.append(p.velocity[0, 0] + p.radius[0] * p.omega[0, 2])
        vel.append(p.velocity[0, 0])
    times, slip, vel = np.array(times), np.array(slip), np.array(vel)
    # the slip velocity decreases linearly while the grain slides: its zero, extrapolated from
    # the sliding phase, is the spin-up time (sampling the crossing itself would pick up the
    # tangential-spring oscillation that follows it)
    sliding = slip > 0.1 * speed
    rate, offset = np.polyfit(times[sliding], slip[sliding], 1)
    t_stick = -offset / rate
    late = times > 1.5 * t_roll
    params = {"t_col": t_col}
    return [
        compare("dem_rolling", "time to rolling", "relative", t_stick, t_roll, 0.005,
                "2 v0 / (7 mu g)", parameters=params),
        compare("dem_rolling", "rolling velocity (time average)", "relative",
                float(vel[late].mean()), v_roll, 0.005, "5/7 v0", parameters=params),
    ]


def _oscillation_error(steps_per_contact: float) -> float:
    law = ContactLaw(restitution=0.7, t_col=1e-3, kt_ratio=0.2857, friction=0.25)
    gravity = 1.0
    static = gravity / law.kn_per_mass
    system = setups.grain_on_plane(1.0, 0.0, law, gravity, steps_per_contact=steps_per_contact)
    system.particles.position[0, 1] = 0.5 - 2.0 * static  # released at twice the static overlap
    system.initialise_accelerations()
    steps = int(round(steps_per_contact))  # one t_col: a full damped period
    system.run_steps(steps)
    exact = reference.damped_oscillation(system.time, 2.0 * static, static, law.restitution,
                                         law.t_col)
    return abs((0.5 - system.particles.position[0, 1]) - exact) / static


@validation_case(
    "dem_integrator_order",
    title="Observed order of the Gear predictor-corrector on a smooth damped oscillation",
    reference_source="closed-form damped oscillator (grain pressed on a wall by gravity)",
    tolerance_note="order 3 +- 0.3 (four-value Gear, velocity-dependent force)",
    topic="dem",
    quick={"steps_per_contact": [25, 50, 100, 200]},
    full={"steps_per_contact": [25, 50, 100, 200, 400]},
)
def run_integrator_order(form: Mapping[str, Any]) -> list[Record]:
    spcs = form["steps_per_contact"]
    errors = [_oscillation_error(s) for s in spcs]
    slope = np.polyfit(np.log(spcs), np.log(errors), 1)[0]
    out = [compare("dem_integrator_order", f"overlap error / static overlap, t_col/dt = {s}",
                   "bound", err, 0.0, 1e-2, "closed form", resolution=s,
                   parameters={"steps_per_contact": s}) for s, err in zip(spcs, errors, strict=False)]
    out.append(compare("dem_integrator_order", "observed order", "order", -slope, 3.0, 0.3,
                       "Gear (1971): four-value scheme, global order 3",
                       parameters={"steps_per_contact": spcs}))
    return out


@validation_case(
    "dem_bed",
    title="Settled dry bed of 170 grains in a 4d x 4d periodic box (paper Sec. II C)",
    reference_source="random loose packing of frictional spheres; paper: bed about 9-10 d high",
    tolerance_note="bulk solid fraction in 0.57-0.64; equivalent bed height 9-10 d; "
    "the run (`bedload run` of the config) stopped at rest: kinetic energy below 1e-6 m g d per "
    "grain and every grain static (net force below 1e-3 of its weight)",
    config="configs/validation/dem_bed.toml",
    topic="dem",
    quick={"t_col": 1e-2},
    full={"t_col": 1e-3},
)
def run_bed(form: Mapping[str, Any]) -> list[Record]:
    import tempfile

    config = load_config(ROOT / "configs" / "validation" / "dem_bed.toml")
    with tempfile.TemporaryDirectory() as tmp:
        simulation = build_simulation(config.replace(
            run={"output": str(Path(tmp) / "dem_bed.h5")}, contact={"t_col": form["t_col"]}))
        simulation.run()
    system = simulation.model.system
    phi, height = packing.bed_summary(system)
    params = {"t_col": system.law.t_col, "settling_time": system.time}
    return [
        compare("dem_bed", "bulk solid fraction", "range", phi, [0.57, 0.64], None,
                "random loose to random close packing of spheres", parameters=params),
        compare("dem_bed", "equivalent bed height / d", "range", height, [9.0, 10.0], None,
                PAPER + " C: bed about 9-10 d high", parameters=params),
        compare("dem_bed", "kinetic energy per grain / (m g d) at the end", "bound",
                _energy_per_grain(system), 0.0, 1e-6, "rest criterion", parameters=params),
        compare("dem_bed", "largest net force on a grain / (m g) at the end", "bound",
                float(packing.net_force_ratios(system).max()), 0.0, 1e-3,
                "static-equilibrium criterion", parameters=params),
    ]


def _energy_per_grain(system) -> float:
    p = system.particles
    free = p.kind == FREE
    kt, kr = system.kinetic_energy()
    return (kt + kr) / (int(free.sum()) * float(p.mass[free].mean() * p.diameter[free].mean()))


@validation_case(
    "dem_restart",
    title="Exact restart with open, sliding contacts",
    reference_source="N steps in one go equal N/2 + checkpoint file + restart + N/2, bit for bit",
    tolerance_note="zero difference in every state array; at least one sliding contact at the "
    "checkpoint",
    topic="dem",
    quick={"steps": 4000},
    full={"steps": 20000},
)
def run_restart(form: Mapping[str, Any]) -> list[Record]:
    steps = form["steps"]
    law = ContactLaw(restitution=0.7, t_col=1e-2, kt_ratio=0.2857, friction=0.25)

    def fresh():
        return packing.loose_bed(60, 4.0, 4.0, law, 2.5, np.random.default_rng(7))

    warm = fresh()
    warm.advance(6.0)  # grains have landed: many open, sticking and sliding contacts
    start = warm.state()
    whole = fresh()
    whole.load_state(copy.deepcopy(start))
    whole.run_steps(steps)
    first = fresh()
    first.load_state(copy.deepcopy(start))
    first.run_steps(steps // 2)
    sliding = first.contact_counts()["sliding"]
    saved = _round_trip(first.state())
    second = fresh()
    second.load_state(saved)
    second.run_steps(steps - steps // 2)
    diff = _max_difference(whole.state(), second.state())
    return [
        compare("dem_restart", "max |difference| of state arrays", "bound", diff, 0.0, 0.0,
                "bitwise identity", parameters={"steps": steps}),
        compare("dem_restart", "sliding contacts at the checkpoint", "range", sliding,
                [1, 1e9], None, "test precondition", parameters={"steps": steps}),
    ]


def _round_trip(state: dict) -> dict:
    """The state written to a checkpoint file and read back (``bedload.io.checkpoint``)."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "dem.chk"
        save_checkpoint(path, {"dem": state})
        return load_checkpoint(path)["dem"]


def _max_difference(a, b) -> float:
    if isinstance(a, dict):
        return max(_max_difference(a[k], b[k]) for k in a)
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return math.inf
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a.astype(float) - b.astype(float))))
