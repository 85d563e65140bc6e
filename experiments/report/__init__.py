"""The sweep report: the paper-vs-DEM table and the DEM counterparts of the paper's figures.

:mod:`~experiments.report.data` loads the points of sweep directories, :mod:`~.families` groups
them and fits the paper's laws (the product form in :mod:`~.product`, the paper's numbers in
:mod:`~.paper`), :mod:`~.claims` builds the table (its verdicts and rows in :mod:`~.verdicts`),
:mod:`~.figures` lists the figures (drawn by family in :mod:`~.rate_figures`,
:mod:`~.packing_figures` and :mod:`~.size_figures`) and :mod:`~.page` writes ``index.html``
(``dragcell report``).
"""
