"""The drag law of the unresolved rung: Richardson & Zaki's, as the paper writes it (App. C).

Eq. (C1), F_D = (ρ_p − ρ_f) φ g (⟨u⟩^f − ⟨u⟩^p) / (V_t (1 − φ)^(l−2)), with the Stokes
terminal velocity V_t = V_s = (ρ_p − ρ_f) g d²/(18 η_f) and l = 4.65 (the paper's choices (i)
and (ii) for Re_p ≤ 10), is per unit volume; over n = φ/V_p grains it is, per grain of diameter d,

    f = 3π η_f d (1 − φ)^−(l−2) (u_f − u_p),

eq. (C2) written per grain: Stokes drag hindered by the local solid fraction φ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PAPER_EXPONENT = 4.65
"""Richardson–Zaki exponent l of App. C (the paper's value for its range of Re_p)."""


@dataclass(frozen=True)
class DragLaw:
    """f = c (u_f − u_p), c = 3π η_f d (1 − φ)^−(l−2) (eq. C2 per grain)."""

    viscosity: float
    exponent: float = PAPER_EXPONENT

    def coefficients(self, diameter: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """c of grains of ``diameter`` at the local solid fractions ``phi``."""
        return 3.0 * math.pi * self.viscosity * diameter * (1.0 - phi) ** (2.0 - self.exponent)
