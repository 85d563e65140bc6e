"""The experiments layer: sweeps, studies and reports run on the producers, and what they conclude.

It sits above the producers (:mod:`dem_cell`, :mod:`spring_model`) and the analysis floor
(:mod:`analysis`), imports only downwards and is used by the command line (:mod:`dragcell`).
:mod:`experiments.sweeps` declares and runs sweeps of scenes, :mod:`experiments.report` turns
sweep directories into the paper-vs-DEM report, :mod:`experiments.studies` holds the accuracy
and rate studies of the DEM, :mod:`experiments.results` the paper's programme
(``docs/results/``), and :mod:`experiments.calibration` the per-run calibration table.
"""
