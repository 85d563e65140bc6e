"""The sweep report: the paper-vs-DEM table and the DEM counterparts of the paper's figures.

The page over :mod:`experiments.comparison` (the points, families, fits and the table's
claims): :mod:`~.figures` lists the figures (drawn by family in :mod:`~.rate_figures`,
:mod:`~.packing_figures` and :mod:`~.size_figures`, with what they share in :mod:`~.panels`)
and :mod:`~.page` writes ``index.html`` (``dragcell report``).
"""
