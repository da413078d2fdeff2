"""Immersed-boundary method: solid fraction α_IBM, forcing (eq. 3), loads (eqs. 6–7), stresslet.

- ``nodes``: ``NodeSet`` (geometry of one staggered set), ``build_markers``, ``solid_fraction``;
- ``boundary``: ``ImmersedBoundary`` (markers of u, v, w and the centres, forcing, integrals);
- ``loads``: ``hydrodynamic_loads`` → ``HydroLoads`` (force, torque, stresslet);
See docs/ibm.md.
"""

from bedload.ibm.boundary import FieldMoments, ForcingSums, ImmersedBoundary
from bedload.ibm.loads import HydroLoads, hydrodynamic_loads
from bedload.ibm.nodes import Markers, NodeSet, build_markers, solid_fraction

__all__ = [
    "FieldMoments", "ForcingSums", "HydroLoads", "ImmersedBoundary", "Markers",
    "NodeSet", "build_markers", "hydrodynamic_loads", "solid_fraction",
]
