"""The experiments layer: sweeps, studies and reports run on the producers, and what they conclude.

It sits above the producers (:mod:`dem_cell`, :mod:`spring_model`) and the analysis floor
(:mod:`analysis`), imports only downwards and is used by the command line (:mod:`dragcell`).
Inside it are floors too (``tests/test_structure.py``): :mod:`experiments.sweeps` declares and
runs sweeps of scenes; on it, :mod:`experiments.comparison` loads their points and judges them
against the paper (families, fits, verdicts, the paper-vs-DEM claims), beside
:mod:`experiments.plan` (a sweep's power and cost, from a pilot) and
:mod:`experiments.calibration_table` (the per-run calibration table of ``dragcell calibrate``);
on those, :mod:`experiments.report` draws the sweep report and :mod:`experiments.studies` holds
the accuracy and rate studies of the DEM; on top, :mod:`experiments.results` writes the paper's
programme (``docs/results/``), the sweep report included.
"""
