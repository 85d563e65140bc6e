"""The experiments layer: the paper's programme run on the producers, and what it concludes.

It sits above the producers (:mod:`dem_cell`, :mod:`spring_model`) and the analysis floor
(:mod:`analysis`) and imports only downwards.  :mod:`experiments.friction` fits the one
parameter the paper does not give (the plate friction mu_b); :mod:`experiments.results`
turns the programme's sweep directories into ``docs/results/``.
"""
