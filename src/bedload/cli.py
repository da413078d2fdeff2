"""The ``bedload`` command: run | upscale | fit | plot | reproduce | ladder | sweep | validate | bench | info | close.

Every user error is one line on stderr and exit code 2 (``BedloadError``); a run that goes
unstable exits with 3 after keeping its last good checkpoint. Stages that live in their own
packages (``upscale``, ``fit``, ``plot``) contribute their arguments through a module with
``add_arguments(parser)`` and ``main(args) -> int``, imported only when that command runs (or
asks for ``--help``), so ``bedload --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import Any

from bedload import build_simulation, load_config
from bedload.config import check_machine
from bedload.errors import BedloadError, ConfigError
from bedload.io.paths import checkpointing, output_path
from bedload.progress import configure_cli_logging
from bedload.scenes import get_kind
from bedload.version import __version__

# command -> (module providing add_arguments/main, one-line help)
STAGE_COMMANDS = {
    "upscale": ("bedload.upscaling.command", "coarse-grain a run file into mesoscale profiles"),
    "fit": ("bedload.rheology.command", "fit rheological laws to profiles files"),
    "plot": ("bedload.plots.command", "draw the figures of run, profiles and fits files"),
    "reproduce": ("bedload.reproduction.command",
                  "run a reproduction of the paper end to end (run, upscale, fit, records)"),
    "ladder": ("bedload.ladder.command",
               "measure the fidelity ladder (continuum, unresolved, resolved runs) of a case"),
    "sweep": ("bedload.sweep.command",
              "run a folder of case configs on a Dask cluster (run, upscale, fit, cross-case fits)"),
}


def _stage_module(name: str) -> Any | None:
    module_name = STAGE_COMMANDS[name][0]
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and module_name.startswith(exc.name):
            return None
        raise


def build_parser(argv: Sequence[str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bedload",
        description="Particle-resolved simulation of bedload transport (IBM-DEM) and its "
        "upscaling to continuum rheology (Fry et al., Phys. Rev. Fluids 9, 024304, 2024).",
    )
    parser.add_argument("--version", action="version", version=f"bedload {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("run", help="run the simulation described by a config file")
    p.add_argument("config", metavar="CONFIG", help="TOML config file")
    p.add_argument("--resume", metavar="CHECKPOINT", help="continue from this checkpoint")
    p.add_argument("-o", "--output", metavar="RUN.h5", help="run file (default: from config)")
    p.add_argument("--start-from", metavar="CHECKPOINT",
                   help="start from another run's checkpoint (e.g. a coarser grid's): its grains "
                   "and interpolated fluid, its time; no initialisation")
    p.add_argument("--wall-limit", metavar="DURATION", type=wall_duration,
                   help="write a checkpoint and stop cleanly before this much wall time (e.g. "
                   "90m, 2h, 1h30m, 5400s; a batch system's limit), to be resumed with --resume")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing run file and checkpoint (a resume appends to its "
                   "own run file without this)")
    p.add_argument("--allow-config-change", action="store_true",
                   help="resume although keys that change the physics differ from the "
                   "checkpoint's config (the changes are recorded in the run file)")

    wanted = argv[0] if argv else None
    for name, (_, help_text) in STAGE_COMMANDS.items():
        p = sub.add_parser(name, help=help_text)
        module = _stage_module(name) if wanted == name else None
        if module is not None:
            module.add_arguments(p)
        else:
            p.add_argument("args", nargs=argparse.REMAINDER)

    p = sub.add_parser("validate", help="run validation cases against references")
    p.add_argument("cases", nargs="*", metavar="CASE", help="cases to run (default: all)")
    p.add_argument("--quick", action="store_true", help="run the quick forms (as CI does)")
    p.add_argument("--json", metavar="FILE", help="also write the records of the cases run")
    p.add_argument("--list", action="store_true", help="print one case name per line")
    p.add_argument(
        "--report", action="store_true",
        help="rebuild docs/validation.md, the speed-accuracy chart and the stability map",
    )

    p = sub.add_parser("bench", help="measure speed; writes src/bedload/data/benchmarks/<scene>.json")
    p.add_argument("scenes", nargs="*", metavar="SCENE",
                   help="coupled, dem, fft, fluid, threading, upscale, viscous (default: all)")
    p.add_argument("--json", metavar="FILE", help="also write all results to FILE")
    p.add_argument("--quick", action="store_true", help="a short smoke run, nothing saved")
    p.add_argument("--report", action="store_true", help="rebuild docs/performance.md")

    p = sub.add_parser("close", help="clear the open-for-write flag a killed run left in its "
                       "run file, so that plain h5py opens it")
    p.add_argument("files", nargs="+", metavar="RUN.h5")

    p = sub.add_parser("info", help="derived numbers of a config, or a summary of a run file")
    p.add_argument("target", nargs="?", metavar="CONFIG|FILE")
    p.add_argument("--kinds", action="store_true", help="list the scene kinds")
    return parser


def wall_duration(text: str) -> float:
    """Seconds in ``2h``, ``90m``, ``1h30m``, ``45s`` or a plain number of seconds."""
    import re

    match = re.fullmatch(r"\s*(?:(\d+(?:\.\d+)?)h)?\s*(?:(\d+(?:\.\d+)?)m)?\s*(?:(\d+(?:\.\d+)?)s?)?\s*",
                         text)
    if not text.strip() or match is None:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a duration such as 2h, 90m, 1h30m")
    hours, minutes, seconds = (float(g) if g else 0.0 for g in match.groups())
    total = 3600.0 * hours + 60.0 * minutes + seconds
    if not total > 0:
        raise argparse.ArgumentTypeError(f"{text!r}: the wall limit must be positive")
    return total


def cmd_run(args: argparse.Namespace) -> int:
    from bedload.resume import resume_changes
    from bedload.scenes.refine import start_from

    config = load_config(args.config)
    if args.output:
        config = config.replace(run={"output": args.output})
    if args.resume and args.start_from:
        raise BedloadError("--resume and --start-from exclude each other")
    check_machine(config)
    try:
        simulation = build_simulation(config)  # refuses configs measured unstable; writes nothing
    except ConfigError as exc:
        raise ConfigError(_in_file(args.config, str(exc))) from None
    _check_outputs(config, args)
    simulation.wall_limit_s = args.wall_limit
    if args.start_from:
        start_from(simulation, get_kind(config.kind), args.start_from)
        return 0
    simulation.config_changes = (resume_changes(config, args.config, args.resume,
                                                args.allow_config_change) if args.resume else [])
    simulation.run(resume=args.resume)
    return 0


def _check_outputs(config: Any, args: argparse.Namespace) -> None:
    """A fresh run neither writes into a folder nor replaces a run file or checkpoint without
    ``--overwrite``; a resume appends to its own run file."""
    fresh = args.resume is None
    output_path(config["run"]["output"], "run file", args.overwrite or not fresh)
    checkpoint = checkpointing(config).get("checkpoint_path")
    if checkpoint is not None:
        output_path(checkpoint, "checkpoint", args.overwrite or not fresh)


def _in_file(path: str, message: str) -> str:
    """``message`` naming the file ``path`` it is about (once)."""
    return message if message.startswith(f"{path}: ") else f"{path}: {message}"


def cmd_stage(args: argparse.Namespace) -> int:
    module = _stage_module(args.command)
    if module is None:
        raise BedloadError(f"`bedload {args.command}` is not available yet in this version")
    return int(module.main(args) or 0)


def cmd_validate(args: argparse.Namespace) -> int:
    from bedload.validation.command import main

    return main(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from bedload.bench.command import main

    return main(args)


def cmd_info(args: argparse.Namespace) -> int:
    from bedload.info import main

    return main(args)


def cmd_close(args: argparse.Namespace) -> int:
    from bedload.io.hdf5 import clear_write_flag

    for path in args.files:
        state = "flag cleared" if clear_write_flag(path) else "no flag was set"
        print(f"{path}: {state}")
    return 0


COMMANDS = {
    "run": cmd_run,
    "upscale": cmd_stage,
    "fit": cmd_stage,
    "plot": cmd_stage,
    "reproduce": cmd_stage,
    "ladder": cmd_stage,
    "sweep": cmd_stage,
    "validate": cmd_validate,
    "bench": cmd_bench,
    "info": cmd_info,
    "close": cmd_close,
}


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    log = configure_cli_logging(sys.stderr)
    try:
        args = build_parser(argv).parse_args(argv)
        return COMMANDS[args.command](args)
    except BedloadError as exc:
        log.end_line()
        print(f"bedload: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        log.end_line()
        print("bedload: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into a reader that stopped (e.g. `| head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    finally:
        log.detach()
