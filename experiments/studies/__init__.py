"""Studies of the DEM itself: speed against accuracy over numerical settings, and the drive rate.

Each study is a generated sweep run by the sweep engine (:mod:`experiments.sweeps`) into an
ordinary sweep directory, plus a post-processing step over that directory that writes its
tables and charts.  :mod:`~experiments.studies.paired` holds what both share: a study's design
(labelled settings on paired seeds) as a sweep, and its runs read back by setting and seed.
:mod:`~experiments.studies.accuracy` (``dragcell accuracy``) runs seed ensembles at a fine
reference and at cheaper settings and judges each in units of one run's noise;
:mod:`~experiments.studies.rate` (``dragcell rate-study``) measures the quasi-static range.
"""
