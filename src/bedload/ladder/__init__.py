"""``bedload ladder``: the fidelity ladder measured (docs/ladder.md).

For each ``LadderCase`` (``bedload.ladder.cases``) the same Couette cell at every rung: rung 0,
the steady continuum model (``bedload.continuum``) with the paper's laws and with the resolved
run's own fits; rung 1, the unresolved Euler–Lagrange model (``bedload.unresolved``), run and
upscaled here; the resolved IBM–DEM runs of ``bedload reproduce`` (d/Δx = 5, and 10 once its
summary exists). ``bedload.ladder.pipeline`` gathers them into one record per case
(``docs/ladder/<case>.json``), ``bedload.ladder.metrics`` measures each rung against the finest
resolved run with that run's 95 % band, and ``bedload.ladder.report`` writes docs/ladder.md and
the chart from the records alone.
"""
