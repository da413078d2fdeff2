"""Figure families of the upscaling stage, drawn from profiles files (``bedload upscale``).

* ``profiles``  Fig. 1(d): φ, ⟨u_x⟩^f and ⟨u_px⟩^p against y, with 95 % bands;
* ``flux``      Fig. 2: q(t)/(V_s d), its f_conv of eq. (8) and the window mean;
* ``balances``  Figs. 3–6: every term of eqs. (42)–(49) with ζ_b, and the stress parts with the
  integrated stress (ζ_ic), one figure per phase and direction;
* ``hg-sensitivity`` Fig. 20: velocity and φ profiles of several profiles files (several h_g).

Vertical forces are scaled by ρ_f|g|, horizontal ones by η_f Γ̇/d, velocities by V_s =
(r − 1)|g| d²/(18 η_f) where the paper does.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from bedload.plots import figure_family
from bedload.upscaling import open_profiles


def _open(path: Path):
    return open_profiles(path)


def _stokes_velocity(ds) -> float:
    a = ds.attrs
    grav = float(np.linalg.norm(a["g"]))
    return (a["density_ratio"] - 1.0) * grav * a["d"] ** 2 / (18.0 * a["eta_f"])


def _band(ax, ds, name, y, scale=1.0, color=None):
    lo, hi = f"{name}_lo", f"{name}_hi"
    if lo in ds and np.isfinite(ds[lo].values).any():
        ax.fill_betweenx(y, ds[lo].values / scale, ds[hi].values / scale, color=color, alpha=0.25,
                         lw=0)


@figure_family("profiles", help="Fig. 1(d): phi, fluid and granular velocity against y")
def draw_profiles(paths: Sequence[Path], output: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    written = []
    for path in paths:
        ds = _open(path)
        y = ds.y.values / ds.attrs["d"]
        fig, ax = plt.subplots(figsize=(4.5, 5))
        ax.plot(ds.u_f.values, y, color="tab:blue", label=r"$\langle u_x\rangle^f$")
        _band(ax, ds, "u_f", y, color="tab:blue")
        # as in Fig. 1(d): the granular velocity dashed where phi < 0.025
        dense = ds.phi.values >= 0.025
        u_p = ds.u_p.values
        ax.plot(np.where(dense, u_p, np.nan), y, color="tab:red",
                label=r"$\langle u_{px}\rangle^p$")
        ax.plot(np.where(dense, np.nan, u_p), y, color="tab:red", ls="--")
        _band(ax, ds, "u_p", y, color="tab:red")
        ax.set_xlabel(r"velocity / $\dot\Gamma d$")
        ax.set_ylabel("y / d")
        ax2 = ax.twiny()
        ax2.plot(ds.phi.values, y, color="k", label=r"$\phi$")
        _band(ax2, ds, "phi", y, color="k")
        ax2.set_xlabel(r"$\phi$")
        ax.axhline(ds.attrs["h_bed"] / ds.attrs["d"], color="gray", ls=":", lw=1)
        ax.legend(loc="upper left", frameon=False)
        ax.set_title(f"h_g = {ds.attrs['hg']:g}", fontsize=9)
        fig.tight_layout()
        written.append(output / f"{path.stem}_profiles.png")
        fig.savefig(written[-1], dpi=120)
        plt.close(fig)
    return written


@figure_family("flux", help="Fig. 2: granular flux q(t), its f_conv (eq. 8) and window mean")
def draw_flux(paths: Sequence[Path], output: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    written = []
    for path in paths:
        ds = _open(path)
        scale = _stokes_velocity(ds) * ds.attrs["d"]
        fig, ax = plt.subplots(figsize=(6, 3.5))
        t = ds.t_series.values
        ax.plot(t, ds.q_series.values / scale, color="k", lw=0.8, label="q")
        ax.plot(t, ds.q_conv.values / scale, color="tab:blue", label=r"$q_{conv}$ (eq. 8)")
        ax.hlines(ds.attrs["q_mean"] / scale, ds.attrs["t0"], ds.attrs["t1"], color="tab:red",
                  label="window mean")
        ax.set_xlabel(r"t $\dot\Gamma$")
        ax.set_ylabel(r"q / $V_s d$")
        ax.legend(frameon=False)
        fig.tight_layout()
        written.append(output / f"{path.stem}_flux.png")
        fig.savefig(written[-1], dpi=120)
        plt.close(fig)
    return written


_TERMS = {"f": ("inertia", "stress", "f1", "weight"),
          "p": ("inertia", "stress", "buoyancy", "f1", "weight")}
_PARTS = {"f": ("pressure", "viscous", "stresslet", "reynolds"),
          "p": ("contact", "kinetic", "contact_line")}


@figure_family("balances", help="Figs. 3-6: momentum balance terms, errors and stress parts")
def draw_balances(paths: Sequence[Path], output: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    written = []
    for path in paths:
        ds = _open(path)
        a = ds.attrs
        y = ds.y.values / a["d"]
        wall = ds.near_wall.values
        for phase in "fp":
            for i in "xy":
                force_scale = (a["rho_f"] * float(np.linalg.norm(a["g"])) if i == "y"
                               else a["eta_f"] / a["d"])
                stress_scale = force_scale * a["d"]
                fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8, 5), sharey=True)
                for term in _TERMS[phase]:
                    ax1.plot(ds[f"bal_{phase}_{i}_{term}"].values / force_scale, y, label=term)
                ax1.plot(ds[f"zeta_b_{phase}_{i}"].values / force_scale, y, "k:",
                         label=r"$\zeta_b$")
                comp = f"{i}y"
                ax2.plot(ds[f"Sigma_{phase}_{comp}"].values / stress_scale, y, lw=2,
                         label=rf"$\Sigma^{phase}_{{{comp}}}$")
                for part in _PARTS[phase]:
                    values = ds[f"Sigma_{phase}_{comp}_{part}"].values
                    if np.isfinite(values).any():  # contact_line needs contact lists
                        ax2.plot(values / stress_scale, y, label=part)
                ax2.plot(ds[f"Sigma_{phase}_{i}y_int"].values / stress_scale, y, "k:",
                         label="integrated")
                for ax in (ax1, ax2):
                    ax.axhspan(y[0], y[wall & (y < y.mean())].max(initial=y[0]), color="0.9")
                    ax.axhspan(y[wall & (y > y.mean())].min(initial=y[-1]), y[-1], color="0.9")
                    ax.legend(frameon=False, fontsize=7)
                unit = r"$\rho_f g$" if i == "y" else r"$\eta_f\dot\Gamma/d$"
                ax1.set_xlabel(f"force density / {unit}")
                ax2.set_xlabel(f"stress / {unit} d")
                ax1.set_ylabel("y / d")
                fig.suptitle(f"{'fluid' if phase == 'f' else 'granular'} phase, {i} balance "
                             f"(grey: near the walls)", fontsize=9)
                fig.tight_layout()
                written.append(output / f"{path.stem}_balance_{phase}_{i}.png")
                fig.savefig(written[-1], dpi=120)
                plt.close(fig)
    return written


@figure_family("hg-sensitivity",
               help="Fig. 20: velocity and phi profiles for several h_g (one file each)")
def draw_hg(paths: Sequence[Path], output: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8, 5), sharey=True)
    for k, path in enumerate(paths):
        ds = _open(path)
        color = f"C{k}"
        y = ds.y.values / ds.attrs["d"]
        vs = _stokes_velocity(ds)
        label = f"h_g = {ds.attrs['hg']:g}"
        ax1.plot(ds.u_f.values / vs, y, "--", color=color)
        ax1.plot(ds.u_p.values / vs, y, "-", color=color, label=label)
        ax2.plot(ds.phi.values, y, color=color, label=label)
    ax1.set_xlabel(r"velocity / $V_s$ (dashed: fluid, solid: grains)")
    ax2.set_xlabel(r"$\phi$")
    ax1.set_ylabel("y / d")
    ax2.legend(frameon=False)
    fig.tight_layout()
    out = output / "hg_sensitivity.png"
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return [out]
