"""Analysis of drag-force series: one pipeline for DEM, model and gauge-log data.

Every function takes plain arrays (forces [N], sampling interval [s]) and returns frozen
dataclasses, so a series from the DEM, the spring model or a lab's gauge log goes through the
same code.
"""

import lazy_loader

# The names load on first use: importing one submodule does not import them all, so the
# command line and the processes it spawns start without the whole scientific stack.
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "avalanches": [
            "Avalanches",
            "duration_distribution",
            "find_avalanches",
            "k_eff",
            "rate_distribution",
            "rate_peak",
            "size_distribution",
            "size_duration_histogram",
        ],
        "correlation": [
            "autocorrelation",
            "correlation_length",
            "correlation_time",
            "initial_decay",
        ],
        "critical": ["gamma_c_fit", "reduced_packing"],
        "errors": ["InputError"],
        "exponents": ["PowerLawInterval", "power_law_interval"],
        "fits": ["log_fit", "power_law_fit"],
        "frames": ["to_dataframe", "to_dataset"],
        "gauge": ["Gauge", "GaugeReading", "gauge_reading"],
        "pipeline": ["RunSummary", "SceneIdentity", "cross_run", "report", "summarize"],
        "readers": ["read_gauge_log", "read_series"],
        "runfile": ["RunWriter", "write_series"],
        "series": ["FORCE_UNITS", "ForceSeries", "G_STANDARD"],
        "spectra": [
            "collapse_by_amplitude",
            "collapse_by_rate",
            "power_spectrum",
            "spectral_exponent",
        ],
        "stats": ["force_distribution", "ks_distance", "moments"],
        "transition": ["TransitionComparison", "below_floor", "compare_transition"],
    },
)
