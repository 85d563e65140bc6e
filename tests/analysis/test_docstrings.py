"""Run the Examples sections of the analysis modules (each has a known answer)."""

import doctest
import importlib

import pytest

MODULES = [
    "analysis.stats",
    "analysis.spectra",
    "analysis.correlation",
    "analysis.avalanches",
    "analysis.fits",
    "analysis.critical",
    "analysis.transition",
    "analysis.exponents",
    "analysis.jsondata",
    "analysis.pipeline",
    "experiments.comparison.verdicts",
]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
