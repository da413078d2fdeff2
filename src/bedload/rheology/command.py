"""``bedload fit PROFILES.h5... -o fits.json``: fit the rheological laws to profiles files.

Per case (one profiles file each, (Re_p, theta) from its attrs): beta of eq. (32), phi_m of
eq. (30), (phi_c, b) of eq. (37), (mu1, mu2, sqrt(K0)) of eq. (38). Across cases (when more
than one file is given): (beta0, a) of eq. (51) from the per-case beta, and the granular laws
fitted to all cases' points together. The fits file layout is in docs/rheology.md.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bedload.errors import BedloadError, RunFileError
from bedload.io.paths import output_path
from bedload.rheology import fits, laws
from bedload.rheology.profiles import Profiles, read_profiles
from bedload.version import __version__

FITS_FORMAT = "bedload-fits"
FITS_VERSION = 1


@dataclass(frozen=True)
class FitSettings:
    """Windows of the fits and the correlation length of the points (None: h_g of each file)."""

    beta_phi: tuple[float, float] = fits.BETA_PHI
    phi_m_phi: tuple[float, float] = fits.PHI_M_PHI
    granular_phi: tuple[float, float] = fits.GRANULAR_PHI
    granular_k: tuple[float, float] = fits.GRANULAR_K
    correlation_length: float | None = None
    keep_going: bool = False


def _attempt(name: str, func: Callable[[], fits.FitResult], settings: FitSettings,
             errors: list[str], where: str) -> tuple[fits.FitResult | None, dict[str, Any]]:
    try:
        result = func()
    except BedloadError as exc:
        if not settings.keep_going:
            raise
        message = str(exc)
        errors.append(f"{name}: {message}" if message.startswith(where) else
                      f"{where}: {name}: {message}")
        return None, {"error": str(exc)}
    return result, result.to_json()


def fit_cases(cases: Sequence[Profiles], settings: FitSettings = FitSettings()) -> dict[str, Any]:
    """Every fit of every case and the fits across cases, as the fits-file dictionary."""
    if not cases:
        raise BedloadError("bedload fit: no profiles files given")
    cl = settings.correlation_length
    errors: list[str] = []
    per_case = []
    betas = []
    for p in cases:
        entries: dict[str, Any] = {}
        jobs: dict[str, Callable[[], fits.FitResult]] = {
            "beta": lambda p=p: fits.fit_beta(p, settings.beta_phi, cl),
            "phi_m": lambda p=p: fits.fit_phi_m(p, settings.phi_m_phi, cl),
            "phi_k": lambda p=p: fits.fit_phi_k(p, settings.granular_phi, settings.granular_k, cl),
            "mu_k": lambda p=p: fits.fit_mu_k(p, settings.granular_phi, settings.granular_k, cl),
        }
        for name, job in jobs.items():
            result, entries[name] = _attempt(name, job, settings, errors, p.source)
            if name == "beta" and result is not None:
                betas.append(fits.CaseBeta(p.re_p, p.theta, p.density_ratio, result["beta"]))
        per_case.append({
            "source": p.source, "Re_p": p.re_p, "theta": p.theta, "density_ratio": p.density_ratio,
            "Ga": float(laws.galileo(p.re_p, p.theta)), "hg": p.hg,
            "beta_eq51": float(laws.beta_from_re_theta(p.re_p, p.theta, p.density_ratio)),
            "fits": entries,
        })
    across = fit_across(cases, betas, settings, errors) if len(cases) > 1 else {}
    return {
        "format": FITS_FORMAT, "version": FITS_VERSION, "bedload_version": __version__,
        "confidence": fits.CONFIDENCE,
        "settings": {
            "beta_phi": list(settings.beta_phi), "phi_m_phi": list(settings.phi_m_phi),
            "granular_phi": list(settings.granular_phi), "granular_k": list(settings.granular_k),
            "correlation_length": "hg" if cl is None else cl,
            "excluded": ["static", "near_wall"],
        },
        "cases": per_case, "global": across, "errors": errors,
    }


def fit_across(cases: Sequence[Profiles], betas: Sequence[fits.CaseBeta],
               settings: FitSettings = FitSettings(), errors: list[str] | None = None,
               which: Sequence[str] = ("beta_scaling", "phi_k", "mu_k")) -> dict[str, Any]:
    """The fits across cases, as the fits file's ``global`` entry: (beta0, a) of eq. (51) from
    the per-case ``betas``, and (phi_c, b) of eq. (37) and (mu1, mu2, sqrt(K0)) of eq. (38)
    fitted to every case's points together; only the fits named in ``which``. With
    ``settings.keep_going`` a fit that cannot be made is an error entry and a line of
    ``errors``."""
    cl = settings.correlation_length
    errors = [] if errors is None else errors
    jobs: dict[str, Callable[[], fits.FitResult]] = {
        "beta_scaling": lambda: fits.fit_beta_scaling(betas),
        "phi_k": lambda: fits.fit_phi_k(cases, settings.granular_phi, settings.granular_k, cl),
        "mu_k": lambda: fits.fit_mu_k(cases, settings.granular_phi, settings.granular_k, cl),
    }
    return {name: _attempt(name, job, settings, errors, "all cases")[1]
            for name, job in jobs.items() if name in which}


def read_json_file(path: str | Path, what: str, formats: Sequence[str], hint: str = "") -> dict[str, Any]:
    """A JSON file of ``bedload`` whose ``format`` is one of ``formats``; else a one-line
    ``RunFileError`` naming the file and ``what`` it should be, then ``hint``."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise RunFileError(f"{path}: not a readable {what} ({exc}){hint}") from None
    if not isinstance(data, dict) or data.get("format") not in formats:
        raise RunFileError(f"{path}: not a bedload {what}{hint}")
    return data


def read_fits_file(path: str | Path) -> dict[str, Any]:
    """A fits file written by ``bedload fit`` (checked format)."""
    return read_json_file(path, "fits file", (FITS_FORMAT,))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__.splitlines()[0]
    parser.add_argument("files", nargs="+", metavar="PROFILES.h5", help="profiles files")
    parser.add_argument("-o", "--output", default="fits.json", metavar="FITS.json",
                        help="fits file to write (default: fits.json)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing fits file")
    windows = [
        ("--beta-phi", fits.BETA_PHI, "phi window of the beta fit"),
        ("--phi-m-phi", fits.PHI_M_PHI, "phi window of the Krieger-Dougherty phi_m fit"),
        ("--granular-phi", fits.GRANULAR_PHI, "phi window of the phi(K) and mu(K) fits"),
        ("--granular-k", fits.GRANULAR_K, "K window of the phi(K) and mu(K) fits"),
    ]
    for flag, default, text in windows:
        parser.add_argument(flag, nargs=2, type=float, default=list(default), metavar=("LO", "HI"),
                            help=f"{text} (default: {default[0]:g} {default[1]:g})")
    parser.add_argument("--correlation-length", type=float, default=None, metavar="L",
                        help="correlation length of the noise between points, in d "
                        "(default: h_g of each file; 0: independent points)")
    parser.add_argument("--keep-going", action="store_true",
                        help="record a fit that cannot be made as an error entry and go on")


def main(args: argparse.Namespace) -> int:
    out = output_path(args.output, "fits file", args.overwrite)
    settings = FitSettings(
        tuple(args.beta_phi), tuple(args.phi_m_phi), tuple(args.granular_phi),
        tuple(args.granular_k), args.correlation_length, args.keep_going,
    )
    cases = [read_profiles(f) for f in args.files]
    result = fit_cases(cases, settings)
    out.write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    for case in result["cases"]:
        print(f"{case['source']} (Re_p = {case['Re_p']:g}, theta = {case['theta']:g}):")
        _print_fits(case["fits"])
    if result["global"]:
        print("all cases:")
        _print_fits(result["global"])
    for line in result["errors"]:
        print(f"bedload fit: warning: {line}")
    print(f"wrote {out}")
    return 0


def _print_fits(entries: dict[str, Any]) -> None:
    for name, entry in entries.items():
        if "error" in entry:
            print(f"  {name}: not fitted ({entry['error']})")
            continue
        parts = [f"{k} = {v['value']:.4g} [{v['ci_low']:.4g}, {v['ci_high']:.4g}]"
                 for k, v in entry["parameters"].items()]
        dof = entry["dof"]
        dof_text = f"{dof:.1f}" if math.isfinite(dof) else "inf"
        print(f"  {name}: {', '.join(parts)}  ({entry['n_points']} points, dof {dof_text}, "
              f"rms {entry['residual_rms']:.3g})")
