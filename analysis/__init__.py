"""Analysis of drag-force series: one pipeline for DEM, model and gauge-log data.

Every function takes plain arrays (forces [N], sampling interval [s]) and returns frozen
dataclasses, so a series from the DEM, the spring model or a lab's gauge log goes through the
same code.
"""

from .avalanches import (
    Avalanches,
    duration_distribution,
    find_avalanches,
    k_eff,
    rate_distribution,
    rate_peak,
    size_distribution,
    size_duration_histogram,
)
from .correlation import autocorrelation, correlation_length, correlation_time, initial_decay
from .critical import gamma_c_fit, reduced_packing
from .errors import InputError
from .exponents import PowerLawInterval, power_law_interval
from .fits import log_fit, power_law_fit
from .frames import to_dataframe, to_dataset
from .gauge import Gauge, GaugeReading, gauge_reading
from .pipeline import RunSummary, SceneIdentity, cross_run, report, summarize
from .readers import read_gauge_log, read_series
from .runfile import RunWriter, write_series
from .series import FORCE_UNITS, G_STANDARD, ForceSeries
from .spectra import collapse_by_amplitude, collapse_by_rate, power_spectrum, spectral_exponent
from .stats import force_distribution, ks_distance, moments
from .transition import TransitionComparison, below_floor, compare_transition

__all__ = [
    "FORCE_UNITS",
    "G_STANDARD",
    "Avalanches",
    "ForceSeries",
    "Gauge",
    "GaugeReading",
    "InputError",
    "PowerLawInterval",
    "RunSummary",
    "RunWriter",
    "SceneIdentity",
    "TransitionComparison",
    "autocorrelation",
    "below_floor",
    "collapse_by_amplitude",
    "collapse_by_rate",
    "compare_transition",
    "correlation_length",
    "correlation_time",
    "cross_run",
    "duration_distribution",
    "find_avalanches",
    "force_distribution",
    "gauge_reading",
    "gamma_c_fit",
    "initial_decay",
    "k_eff",
    "ks_distance",
    "log_fit",
    "moments",
    "power_law_fit",
    "power_law_interval",
    "power_spectrum",
    "rate_distribution",
    "rate_peak",
    "read_gauge_log",
    "read_series",
    "reduced_packing",
    "report",
    "size_distribution",
    "size_duration_histogram",
    "spectral_exponent",
    "to_dataframe",
    "to_dataset",
    "summarize",
    "write_series",
]
