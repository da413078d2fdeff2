"""Pieces shared by the DEM-only scene kinds (``dem_bed``, ``dem_collision``): the [contact]
section and the contact law it gives (run-file output: ``bedload.io.output``).

Units of DEM-only scenes: the mean diameter d, the fluid density rho_f (grains have density
r = density_ratio) and sqrt(d/g) for time (g = 1), unless a scene says otherwise.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from bedload.dem.contacts import ContactLaw
from bedload.schema import Key, Section

if TYPE_CHECKING:
    from bedload.config import Config

CONTACT_SECTION = Section(
    "contact",
    (
        Key("restitution", float, 0.7, "", "dry restitution coefficient e", low=0, open_low=True, high=1),
        Key("t_col", float, 1e-3, "sqrt(d/g)", "contact duration t_col (paper: <= 1e-3 sqrt(d/g))", low=0, open_low=True),
        Key("kt_ratio", float, 0.2857, "", "tangential / normal stiffness k_t/k_n", low=0),
        Key("friction", float, 0.25, "", "Coulomb friction coefficient mu", low=0),
        Key("steps_per_contact", float, 50.0, "", "t_col / dt_DEM (paper: 50)", low=10),
        Key("skin", float, 0.1, "d", "neighbour-list skin (surface gap)", low=0, open_low=True, high=1),
    ),
    doc="Soft-sphere contact law (paper Sec. II B) and DEM time step.",
)

CONTACT_DERIVED_DOC = {
    "dt_dem": "DEM time step t_col / steps_per_contact [sqrt(d/g)]",
    "kn_per_mass": "normal stiffness per reduced mass (pi^2 + ln^2 e) / t_col^2",
    "cn_per_mass": "normal damping per reduced mass -2 ln e / t_col",
}


def contact_law(config: Config) -> ContactLaw:
    c = config["contact"]
    return ContactLaw(c["restitution"], c["t_col"], c["kt_ratio"], c["friction"])


def contact_derived(config: Config) -> dict[str, float]:
    law = contact_law(config)
    return {"dt_dem": law.dt(config["contact"]["steps_per_contact"]),
            "kn_per_mass": law.kn_per_mass, "cn_per_mass": law.cn_per_mass}
