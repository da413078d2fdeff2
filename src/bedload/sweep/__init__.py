"""``bedload sweep``: the cases of a config folder (Table I of Fry et al. 2024) on a Dask cluster.

One module a responsibility: ``engine`` chooses and opens the cluster (a ``LocalCluster`` by
default, a running scheduler by address, SLURM/PBS through dask-jobqueue), ``tasks`` runs one
case (run → upscale at h_g = d → per-case fits; idempotent, resumed from its checkpoint when
retried), ``results`` gathers the cases into the sweep record and the cross-case fits (and the
generated section of docs/sweep.md), ``command`` is the CLI and its summary table.
"""
