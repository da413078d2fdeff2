"""The stability guard knows the scheme (``bedload.coupling.check_stability``)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from bedload.coupling import (
    BEDLOAD_SCHEME,
    CONVERGED_SCHEME,
    HYDRO_SCHEME,
    CouplingParameters,
    check_stability,
)
from bedload.errors import ConfigError


@pytest.mark.parametrize("scheme", [BEDLOAD_SCHEME, CONVERGED_SCHEME])
def test_iterated_schemes_refuse_rising_grains_the_paper_scheme_accepts(scheme):
    """stability_scheme_map: the subloop projection and the converged forcing blow up for a
    rising grain at r = 0.5, the paper's scheme holds there."""
    check_stability(0.5, 0.5, 0.02, 1.3, CouplingParameters())
    with pytest.raises(ConfigError, match="density ratio 0.5 < 1"):
        check_stability(0.5, 0.5, 0.02, 1.3, scheme)
    check_stability(1.0, 0.5, 0.02, 1.3, scheme)


def test_the_hydrodynamic_virtual_mass_lets_the_converged_forcing_take_rising_grains():
    """stability_scheme_map: HYDRO_SCHEME holds a rising grain at r = 0.3 and 0.5, so the guard
    takes the paper scheme's limit for it; a smaller C_h was not mapped and keeps the refusal."""
    check_stability(0.3, 0.5, 0.02, 1.3, HYDRO_SCHEME)
    with pytest.raises(ConfigError, match="density ratio 0.2 < 0.3"):
        check_stability(0.2, 0.5, 0.02, 1.3, HYDRO_SCHEME)
    with pytest.raises(ConfigError, match="density ratio 0.5 < 1"):
        check_stability(0.5, 0.5, 0.02, 1.3, replace(HYDRO_SCHEME, hydro_virtual_mass=5.0))
