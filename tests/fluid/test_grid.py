"""The MAC grid: layout, unknown ranges, coordinates and bad input."""

import numpy as np
import pytest

from bedload.errors import ConfigError
from bedload.grid import Grid

Z = (0.0, 0.0, 0.0)


def test_shape_and_box():
    g = Grid((4, 6, 2), 0.5, (True, False, True))
    assert g.shape == (6, 8, 4)
    assert g.box == (2.0, 3.0, 1.0)
    assert g.n_cells == 48


def test_unknown_ranges_periodic_and_walls():
    g = Grid((4, 6, 2), 0.5, (True, False, True))
    assert g.interior(0) == ((1, 5), (1, 7), (1, 3))
    # v is normal to the y walls: faces J = 1 and 7 are the walls, unknowns 2..6
    assert g.interior(1) == ((1, 5), (2, 7), (1, 3))
    assert g.interior(None) == ((1, 5), (1, 7), (1, 3))


def test_staggered_coordinates():
    g = Grid((4, 4, 4), 0.25, (False, False, False))
    # u at x-faces: index 1 is the wall x = 0, index n+1 the wall x = L
    assert g.coordinates(0, 0)[1] == 0.0 and g.coordinates(0, 0)[5] == 1.0
    # cell centres: index 1 at dx/2, ghost 0 at -dx/2
    np.testing.assert_allclose(g.coordinates(0, 1)[:2], [-0.125, 0.125])
    x, y, z = g.mesh(2)
    assert x.shape == (6, 1, 1) and z.shape == (1, 1, 6)
    assert z[0, 0, 1] == 0.0


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"cells": (0, 4, 4), "dx": 1.0, "periodic": (True,) * 3}, "positive integers"),
        ({"cells": (4, 4, 4), "dx": -1.0, "periodic": (True,) * 3}, "positive number"),
        ({"cells": (4, 1, 4), "dx": 1.0, "periodic": (True, False, True)}, "at least 2 cells"),
        (
            {"cells": (4, 4, 4), "dx": 1.0, "periodic": (True, False, True),
             "wall_velocity": ((Z, Z), (Z, (0.0, 1.0, 0.0)), (Z, Z))},
            "normal component",
        ),
    ],
)
def test_bad_grids_raise_one_line(kwargs, words):
    with pytest.raises(ConfigError, match=words):
        Grid(**kwargs)
