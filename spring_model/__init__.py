"""Stochastic spring-failure model of Geng & Behringer section IV, simulated exactly.

The model and its event-driven simulation are in :mod:`spring_model.model`, the threshold laws
and their logarithmic decay in :mod:`spring_model.thresholds`, its exact stationary statistics
in :mod:`spring_model.theory`; the model is calibrated from force series by its estimators
(:mod:`spring_model.calibrate`) or by simulation (:mod:`spring_model.simulated`), and
:mod:`spring_model.paper_figures` redraws the paper's Figs. 21-29.  :mod:`spring_model.stepped`
is the time-stepped baseline of the benchmarks.
"""

from .model import Failures, ModelRun, SpringModel, failure_ages, simulate
from .theory import mean_force, single_spring_cdf, single_spring_density
from .thresholds import Exponential, LogDecay, ScipyLaw, ThresholdLaw, Uniform, parse_law

__all__ = [
    "Exponential",
    "Failures",
    "LogDecay",
    "ModelRun",
    "ScipyLaw",
    "SpringModel",
    "ThresholdLaw",
    "Uniform",
    "failure_ages",
    "mean_force",
    "parse_law",
    "simulate",
    "single_spring_cdf",
    "single_spring_density",
]
