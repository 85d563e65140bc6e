"""The sweep report: the paper-vs-DEM table and the DEM counterparts of the paper's figures.

:mod:`~experiments.report.data` loads the points of sweep directories, :mod:`~.families` groups
them and fits the paper's laws (the product form in :mod:`~.product`, the paper's numbers in
:mod:`~.paper`), :mod:`~.verdicts` builds the table, :mod:`~.figures` draws the figures and
:mod:`~.page` writes ``index.html`` (``dragcell report``).
"""
