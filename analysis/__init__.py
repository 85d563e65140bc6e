"""Analysis of drag-force series: one pipeline for DEM, model and gauge-log data."""

from .errors import InputError
from .io import RunWriter, read_gauge_log, read_series, write_series
from .series import FORCE_UNITS, G_STANDARD, ForceSeries

__all__ = ["FORCE_UNITS", "G_STANDARD", "ForceSeries", "InputError", "RunWriter",
           "read_gauge_log", "read_series", "write_series"]
