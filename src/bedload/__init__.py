"""bedload: particle-resolved simulation of bedload transport and its upscaling to rheology.

Implements and extends Fry, Lacaze, Bonometti, Elyakime & Charru, "From discrete to continuum
description of weakly inertial bedload transport", Phys. Rev. Fluids 9, 024304 (2024).

Python API (the CLI uses the same calls)::

    cfg = bedload.load_config("configs/demo.toml")
    sim = bedload.build_simulation(cfg)
    sim.run()
    run = bedload.open_run("runs/demo.h5")
    profiles = bedload.upscale("runs/demo.h5", hg=1.0)
"""

from __future__ import annotations

import json
import os
from typing import TYPE_CHECKING, Any

# OpenMP threads that spin between parallel regions lose most of their time when another
# process holds a core (the coupled step measured 2-3x slower than one thread on a busy 2-core
# machine; docs/decisions.md). Passive waiting costs nothing measurable on a quiet machine. It
# must be set before numba starts its OpenMP runtime, i.e. before the first parallel kernel;
# a value the user set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from bedload.config import Config, config_values, load_config  # noqa: E402
from bedload.scenes import get_kind  # noqa: E402
from bedload.version import __version__  # noqa: E402

if TYPE_CHECKING:
    from bedload.simulation import Simulation

__all__ = ["Config", "__version__", "build_simulation", "load_config", "open_run", "upscale"]


def build_simulation(config: Config) -> Simulation:
    """The ``Simulation`` that ``bedload run`` would execute for ``config``."""
    simulation = get_kind(config.kind).build_simulation(config)
    # what a resume checks against (`bedload run --resume`, docs/hdf5.md)
    simulation.checkpoint_metadata.update(
        scene_kind=config.kind, config_values=json.dumps(config_values(config)))
    return simulation


def open_run(path: Any) -> Any:
    """Open a run file for reading (``bedload.io.runfile.RunFile``)."""
    from bedload.io.runfile import open_run as _open_run

    return _open_run(path)


def upscale(path: Any, **kwargs: Any) -> Any:
    """Coarse-grain a run file into mesoscale profiles (an ``xarray.Dataset``)."""
    from bedload.upscaling import upscale as _upscale

    return _upscale(path, **kwargs)
