"""Sweeps: a base scene plus axes, declared in TOML, run as independent points into one directory.

:mod:`~experiments.sweeps.file` reads a sweep file into its points, :mod:`~.points` holds the
point functions that run one point, :mod:`~.execution` is the coordinator (:func:`run_sweep
<experiments.sweeps.execution.run_sweep>`), :mod:`~.workers` runs points on local processes or
a Dask cluster, and :mod:`~.layout` is the output directory's layout that the report reads too.
"""
