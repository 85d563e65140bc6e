"""Stochastic spring-failure model of Geng & Behringer section IV, simulated exactly."""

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
