"""The sweep report: the paper-vs-DEM table and the DEM counterparts of the paper's figures.

The page over :mod:`experiments.comparison` (the points, families, fits and the table's
claims): :mod:`~.figures` holds every figure and their list (what they share is in
:mod:`~.panels`) and :mod:`~.page` writes ``index.html`` (``dragcell report``).
"""
