"""Stochastic spring-failure model of Geng & Behringer section IV, simulated exactly.

The model and its event-driven simulation are in :mod:`spring_model.model`, the threshold laws
and their logarithmic decay in :mod:`spring_model.thresholds`, its exact stationary statistics
in :mod:`spring_model.theory`; the model is calibrated from force series by its estimators
(:mod:`spring_model.calibrate`) or by simulation (:mod:`spring_model.simulated`), and
:mod:`spring_model.paper_figures` redraws the paper's Figs. 21-29.  :mod:`spring_model.stepped`
is the time-stepped baseline of the benchmarks.
"""

import lazy_loader

# The names load on first use: importing one submodule does not import them all, so the
# command line and the processes it spawns start without the whole scientific stack.
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "model": ["Failures", "ModelRun", "SpringModel", "failure_ages", "simulate"],
        "theory": ["mean_force", "single_spring_cdf", "single_spring_density"],
        "thresholds": [
            "Exponential",
            "LogDecay",
            "ScipyLaw",
            "ThresholdLaw",
            "Uniform",
            "parse_law",
        ],
    },
)
