"""The summaries a force series is calibrated on: the pipeline's statistics as one vector.

:func:`summaries` turns one series into the numbers a calibration by simulation
(:mod:`spring_model.simulated`) matches between an observed series and the model read through
the same gauge and sampling: <F>, std(F), quantiles of F/<F>, the variance-normalised
spectrum in log bins (:func:`spectrum_edges`), the release rate per metre of drive, release
sizes over <F> and durations in samples, and the correlation length dx_c = v t_c.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import avalanches, correlation, spectra
from .series import ForceSeries

#: Quantiles of F/<F> matched [1].
QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
#: Logarithmic frequency bins of the spectrum matched.
SPECTRUM_BINS = 5
#: Names of the summaries, in order.
SUMMARY_NAMES = (
    "mean [N]",
    "std [N]",
    *(f"q{round(100 * q)} of F/<F>" for q in QUANTILES),
    *(f"log10 PSD/var, bin {i}" for i in range(SPECTRUM_BINS)),
    "releases per metre [1/m]",
    "mean release size/<F>",
    "q90 release size/<F>",
    "mean release duration [samples]",
    "fraction of 1-sample releases",
    "dx_c [m]",
)


def spectrum_edges(series: ForceSeries) -> np.ndarray:
    """Edges [Hz] of the log bins of the spectrum summary: lowest Welch frequency to Nyquist."""
    spec = spectra.power_spectrum(series.force, series.dt)
    return np.geomspace(spec.freq[1], spec.freq[-1] * (1 + 1e-9), SPECTRUM_BINS + 1)


def summaries(force: np.ndarray, dt: float, speed: float, edges: np.ndarray) -> np.ndarray:
    """Return the pipeline's summaries of one series, in the order of :data:`SUMMARY_NAMES` (SI).

    NaN where a summary is undetermined (no release; C(t) never below 1/e).
    """
    mean, std = float(force.mean()), float(force.std())
    out = [mean, std, *np.quantile(force / mean, QUANTILES)]
    spec = spectra.power_spectrum(force, dt)
    idx = np.digitize(spec.freq, edges) - 1
    for i in range(SPECTRUM_BINS):
        sel = idx == i
        level = spec.psd[sel].mean() / max(std * std, 1e-300) if sel.any() else math.nan
        out.append(math.log10(level) if level > 0 else math.nan)
    av = avalanches.find_avalanches(force, dt, kind="release")
    steps = av.duration / dt
    if av.count:
        out += [
            av.count / (force.size * dt * speed),
            float(av.size.mean() / mean),
            float(np.quantile(av.size, 0.9) / mean),
            float(steps.mean()),
            float(np.mean(steps < 1.5)),
        ]
    else:
        out += [0.0, math.nan, math.nan, math.nan, math.nan]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # undetermined t_c is NaN here
        tc = correlation.correlation_time(correlation.autocorrelation(force, dt)).t_c
    out.append(tc * speed)
    return np.array(out, dtype=float)
