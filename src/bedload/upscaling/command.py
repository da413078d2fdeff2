"""``bedload upscale RUN.h5 [--hg H] [--window T0 T1] [--samples N] [-o PROFILES.h5]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from bedload.io.paths import output_path
from bedload.upscaling import upscale


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Coarse-grain a run file into mesoscale profiles (Jackson averaging with the Gaussian "
        "kernel of eq. 11): volume fractions, velocities, stresses, momentum balances and "
        "rheology inputs, written to an HDF5 profiles file (docs/profiles.md)."
    )
    parser.add_argument("run", metavar="RUN.h5", help="run file written by `bedload run`")
    parser.add_argument("--hg", type=float, default=None, metavar="H",
                        help="h_g of the kernel, in run length units (default: the mean "
                        "diameter d); at least the grid spacing")
    parser.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"), default=None,
                        help="averaging window (default: the paper's [550, t_max])")
    parser.add_argument("--samples", type=int, default=None, metavar="N",
                        help="snapshots averaged, evenly spread over the window (default: 150 "
                        "in the paper's window, else every snapshot in the window)")
    parser.add_argument("-o", "--output", metavar="PROFILES.h5", default=None,
                        help="profiles file (default: RUN_profiles_hgH.h5 beside the run)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing profiles file")


def default_output(run: Path, hg: float | None) -> Path:
    tag = "d" if hg is None else f"{hg:g}"
    return run.with_name(f"{run.stem}_profiles_hg{tag}.h5")


def main(args: argparse.Namespace) -> int:
    run = Path(args.run)
    output = output_path(args.output or default_output(run, args.hg), "profiles file",
                         args.overwrite)
    ds = upscale(run, hg=args.hg, window=args.window, samples=args.samples, output=output)
    a = ds.attrs
    print(f"upscaled {run} with h_g = {a['hg']:g} over [{a['t0']:g}, {a['t1']:g}] "
          f"({a['samples']} snapshots); h_bed = {a['h_bed']:.3f} ({a['h_bed_method']})")
    print(f"wrote {output}")
    return 0
