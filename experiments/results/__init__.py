"""The paper's programme: from its sweep directories to ``docs/results/`` (``dragcell results``).

:mod:`~experiments.results.page` assembles the page from one :class:`~.sections.Section` per part
of the programme: the plate friction (:mod:`~.friction`) and the packing transition
(:mod:`~.packing`), the rate study (:mod:`~.rate`), the tracer size (:mod:`~.tracer`), the gauge
(:mod:`~.gauge`) and the calibrated model (:mod:`~.calibration`).  A study too large for one
module keeps its section in that module and its numbers, figures or prose in siblings named
after it (``rate_law``, ``rate_figures``; ``tracer_stats``, ``tracer_figures``; ``gauge_stats``,
``gauge_text``; ``calibration_runs``, ``calibration_check``, ``calibration_figures``).
"""
