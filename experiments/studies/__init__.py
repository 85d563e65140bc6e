"""Studies of the DEM itself: speed against accuracy over numerical settings, and the drive rate.

:mod:`~experiments.studies.accuracy` runs seed ensembles at a fine reference and at cheaper
settings (``dragcell accuracy``): its settings and how it judges them in :mod:`~.accuracy_design`,
its CSV and Markdown table in :mod:`~.accuracy_tables`, its chart in :mod:`~.accuracy_charts`.
The rate study (``dragcell rate-study``) measures the
quasi-static range: its design and computation in :mod:`~.rate`, its Markdown tables in
:mod:`~.rate_tables`, its charts in :mod:`~.rate_charts`, the run that writes them in
:mod:`~.rate_study`.
"""
