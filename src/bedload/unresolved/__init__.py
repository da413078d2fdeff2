"""Rung 1 of the fidelity ladder: unresolved Euler–Lagrange (docs/unresolved.md).

The resolved scene's DEM grains in an x–z-averaged 1-D fluid column, coupled by the paper's
Richardson–Zaki drag law (App. C): ``UnresolvedModel`` (``bedload.unresolved.model``) runs
``FluidColumn`` (``column``), ``Projection`` (``projection``, grains onto the y cells) and
``DragLaw`` (``drag``); the scene kind ``bedload_unresolved`` (``bedload.scenes``) builds it.
"""
