"""``bedload plot FAMILY FILE... [-o DIR]``: draw one figure family from result files."""

from __future__ import annotations

import argparse
from pathlib import Path

from bedload.errors import BedloadError
from bedload.plots import all_families


def add_arguments(parser: argparse.ArgumentParser) -> None:
    families = all_families()
    listing = "; ".join(f"{f.name}: {f.help}" for f in families.values()) or "none yet"
    parser.add_argument("family", metavar="FAMILY", help=f"figure family ({listing})")
    parser.add_argument("files", nargs="+", metavar="FILE", help="run, profiles or fits files, or a sweep record")
    parser.add_argument("-o", "--output", default="figures", metavar="DIR",
                        help="folder for the figures (default: figures)")


def main(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    families = all_families()
    if args.family not in families:
        raise BedloadError(
            f"unknown figure family {args.family!r}; known: {', '.join(families) or 'none yet'}"
        )
    paths = [Path(f) for f in args.files]
    for p in paths:
        if not p.exists():
            raise BedloadError(f"{p}: no such file")
        if p.is_dir():
            raise BedloadError(f"{p}: is a folder, not a run, profiles or fits file or a sweep record")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    for written in families[args.family].draw(paths, out):
        print(f"wrote {written}")
    return 0
