"""3-D field output: cell-centred fluid fields in the run file and an XDMF file to open them.

Every ``[run] fields_interval`` the run file gets one row of ``/fields/<name>`` (docs/hdf5.md):

- ``velocity (k_f, nz, ny, nx, 3)``: u, v, w linearly interpolated from the faces to the cell
  centres (``bedload.fluid.operators.cell_centred``);
- ``pressure (k_f, nz, ny, nx)``: the pressure in stress units (for a coupled run the total
  pressure, dynamic plus hydrostatic, as in ``planes/eps_p``);
- ``alpha (k_f, nz, ny, nx)``: the solid fraction α_IBM of the cell centres (coupled runs).

The fields are stored x fastest (index order z, y, x), unlike every other array of the package:
that is the order XDMF readers (ParaView, VisIt) expect for a uniform grid, so the XDMF file
written beside the run file (``write_xdmf``; ``run.h5`` → ``run.xdmf``) opens them with the right
axes and no copy. ``numpy.moveaxis``/``.transpose(2, 1, 0, ...)`` gives (x, y, z) order back.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bedload.fluid import operators as fluid_ops
from bedload.grid import Grid


def field_layout(grid: Grid, with_alpha: bool) -> dict[str, tuple[tuple[int, ...], str]]:
    """Shapes (per output) and dtypes of the fields, for ``RunWriter.create(fields=...)``."""
    nx, ny, nz = grid.cells
    layout = {"velocity": ((nz, ny, nx, 3), "f8"), "pressure": ((nz, ny, nx), "f8")}
    if with_alpha:
        layout["alpha"] = ((nz, ny, nx), "f8")
    return layout


def cell_fields(grid: Grid, velocity: list[np.ndarray], pressure: np.ndarray,
                alpha: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The fields of ``field_layout`` now: ``velocity`` staggered with its ghosts filled,
    ``pressure`` and ``alpha`` full (ghosted) cell-centre arrays."""
    inner = tuple(slice(1, n + 1) for n in grid.cells)
    out = {
        "velocity": np.ascontiguousarray(np.stack(fluid_ops.cell_centred(grid, velocity), axis=-1)
                                         .transpose(2, 1, 0, 3)),
        "pressure": np.ascontiguousarray(pressure[inner].T),
    }
    if alpha is not None:
        out["alpha"] = np.ascontiguousarray(alpha[inner].T)
    return out


def write_xdmf(run_path: str | Path, times: np.ndarray, layout: dict[str, Any], dx: float,
               y_faces: Any = None) -> Path:
    """An XDMF 3 file beside ``run_path`` describing its ``/fields`` as a temporal collection of
    uniform grids (cell-centred attributes; origin at the grid corner, spacing Δx), or with
    ``y_faces`` (a grid stretched in y) of rectilinear grids with those node heights."""
    run_path = Path(run_path)
    target = run_path.with_suffix(".xdmf")
    count = len(times)
    lines = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', " <Domain>",
             '  <Grid Name="fields" GridType="Collection" CollectionType="Temporal">']
    for index, time in enumerate(times):
        shape = None
        attributes = []
        for name, (dims, _) in layout.items():
            dims = tuple(dims)
            shape = dims[:3]
            kind = "Vector" if len(dims) == 4 else "Scalar"
            start = " ".join([f"{index:d}"] + ["0"] * len(dims))
            stride = " ".join(["1"] * (len(dims) + 1))
            extent = " ".join(["1", *map(str, dims)])
            full = " ".join([str(count), *map(str, dims)])
            attributes += [
                f'    <Attribute Name="{name}" AttributeType="{kind}" Center="Cell">',
                f'     <DataItem ItemType="HyperSlab" Dimensions="{" ".join(map(str, dims))}">',
                f'      <DataItem Dimensions="3 {len(dims) + 1}" Format="XML">'
                f"{start} {stride} {extent}</DataItem>",
                f'      <DataItem Dimensions="{full}" NumberType="Float" Precision="8" '
                f'Format="HDF">{run_path.name}:/fields/{name}</DataItem>',
                "     </DataItem>", "    </Attribute>",
            ]
        lines += [f'   <Grid Name="t{index}" GridType="Uniform">',
                  f'    <Time Value="{float(time)!r}"/>', *_geometry(shape, dx, y_faces),
                  *attributes, "   </Grid>"]
    lines += ["  </Grid>", " </Domain>", "</Xdmf>"]
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(target)
    return target


def _geometry(shape: tuple[int, ...], dx: float, y_faces: Any) -> list[str]:
    """The topology and geometry elements of one grid (``shape``: cells as z, y, x)."""
    nodes = " ".join(str(n + 1) for n in shape)
    if y_faces is None:
        return [f'    <Topology TopologyType="3DCoRectMesh" Dimensions="{nodes}"/>',
                '    <Geometry GeometryType="ORIGIN_DXDYDZ">',
                '     <DataItem Dimensions="3" Format="XML">0 0 0</DataItem>',
                f'     <DataItem Dimensions="3" Format="XML">{dx!r} {dx!r} {dx!r}</DataItem>',
                "    </Geometry>"]
    nz, _, nx = shape
    axes = (np.arange(nx + 1) * dx, np.asarray(y_faces, dtype=np.float64), np.arange(nz + 1) * dx)
    return [f'    <Topology TopologyType="3DRectMesh" Dimensions="{nodes}"/>',
            '    <Geometry GeometryType="VXVYVZ">',
            *(f'     <DataItem Dimensions="{len(a)}" Format="XML">{" ".join(repr(float(v)) for v in a)}'
              "</DataItem>" for a in axes),
            "    </Geometry>"]
