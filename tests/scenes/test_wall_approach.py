"""The wall-approach scene (``bedload.scenes.wall_approach``): Brenner's series and the readings."""

import math

import numpy as np
import pytest

from bedload.coupling import CAPPED_SCHEME
from bedload.scenes.wall_approach import approach_forces, box_factor, brenner_resistance


@pytest.mark.parametrize("alpha, tabulated", [(0.5, 9.2518), (1.0, 3.0361), (1.5, 1.8375),
                                              (2.0, 1.4129), (3.0, 1.1252)])
def test_brenner_series_matches_his_table(alpha, tabulated):
    """Brenner (1961), Table 1: λ at h/a = cosh α."""
    assert brenner_resistance(math.cosh(alpha)) == pytest.approx(tabulated, abs=1e-4)


def test_brenner_series_meets_the_lubrication_and_far_field_limits():
    """Near contact λ = 1/ε + ln(1/ε)/5 + 0.971 (Cox & Brenner 1967, ε = gap/a); far away
    λ = 1 + 9a/(8h) + (9a/(8h))² (the method of reflections), to the order after."""
    eps = 1e-3
    assert brenner_resistance(1.0 + eps) == pytest.approx(1.0 / eps + math.log(1.0 / eps) / 5 + 0.971,
                                                          rel=1e-5)
    h = 50.0
    first = 9.0 / (8.0 * h)
    assert brenner_resistance(h) == pytest.approx(1.0 + first + first**2, abs=2.0 * first**3)


def test_the_approach_is_read_at_every_gap_in_order():
    result = approach_forces(4, 0.02, CAPPED_SCHEME, (0.2, 0.4))
    assert result.gaps == (0.4, 0.2) and len(result.force) == 2
    assert np.all(np.isfinite(result.force)) and result.force[1] > result.force[0] > 1.0
    assert box_factor(result) == pytest.approx(result.force[0] / result.brenner[0])
