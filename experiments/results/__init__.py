"""The paper's programme: from its sweep directories to ``docs/results/`` (``dragcell results``).

:mod:`~experiments.results.page` assembles the page from one :class:`~.section.Section` per part
of the programme: the plate friction (:mod:`~.friction`) and the packing transition
(:mod:`~.packing`), the rate study (:mod:`~.rate`), the tracer size (:mod:`~.tracer`), the gauge
(:mod:`~.gauge`) and the calibrated model (:mod:`~.calibration`, its verdict per condition
in :mod:`~.model_verdict`).  Each part is one module: its
statistics, figures, prose and rows together.
"""
