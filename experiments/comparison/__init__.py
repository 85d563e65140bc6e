"""The paper against the DEM as data: the points of sweeps, their families and fits, verdicts.

The floor between the sweeps (:mod:`experiments.sweeps`, which it reads) and the pages that
show it (the sweep report, :mod:`experiments.report`, and the programme's results page,
:mod:`experiments.results`).  :mod:`~.run_points` loads the points of sweep directories
(:class:`~.run_points.RunPoint`), :mod:`~.families` groups them and fits the paper's laws (the
product form in :mod:`~.product`, the paper's numbers in :mod:`~.paper`), :mod:`~.claims`
builds the paper-vs-DEM table claim by claim (the rows over one value per run in
:mod:`~.blocked`; the verdicts, rows and tolerances in :mod:`~.verdicts`).  Nothing here draws
or writes a page.
"""
