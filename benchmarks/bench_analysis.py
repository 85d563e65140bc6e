"""Wall time of the whole single-series pipeline on a 10^7-sample series (target < 5 s).

Run:  python benchmarks/bench_analysis.py [--samples 1e7]
"""

from __future__ import annotations

import argparse
import time

from analysis import avalanches, correlation, spectra, stats
from analysis.pipeline import summarize
from spring_model.model import SpringModel, simulate
from spring_model.thresholds import Exponential


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=float, default=1e7)
    n = int(ap.parse_args().samples)
    model = SpringModel(n=10, k0=1.0, v=1.0, thresholds=Exponential(1.0))
    series = simulate(model, duration=(n - 1) * 0.01, sample_dt=0.01, seed=1).series
    f, dt = series.force, series.dt
    parts = {
        "moments + P(F)": lambda: (stats.moments(f), stats.force_distribution(f, scaled=True)),
        "Welch spectrum": lambda: spectra.power_spectrum(f, dt),
        "autocorrelation + t_c": lambda: correlation.correlation_time(
            correlation.autocorrelation(f, dt)
        ),
        "avalanches + build-ups": lambda: [
            avalanches.rate_peak(avalanches.find_avalanches(f, dt, kind=k))
            for k in ("release", "buildup")
        ],
    }
    for name, job in parts.items():
        t = time.perf_counter()
        job()
        print(f"{name:>24}: {time.perf_counter() - t:6.2f} s")
    t = time.perf_counter()
    summarize(series)
    print(
        f"{'whole pipeline':>24}: {time.perf_counter() - t:6.2f} s for {f.size:.3g} samples "
        "(target < 5 s)"
    )


if __name__ == "__main__":
    main()
