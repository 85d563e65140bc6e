"""Studies of the DEM itself: speed against accuracy over numerical settings, and the drive rate.

:mod:`~experiments.studies.accuracy` runs seed ensembles at a fine reference and at cheaper
settings (``dragcell accuracy``); :mod:`~.rate` measures the quasi-static range (``dragcell
rate-study``), its tables in :mod:`~.rate_tables` and its charts in :mod:`~.rate_charts`.
"""
