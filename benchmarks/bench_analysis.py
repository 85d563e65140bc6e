"""Wall time of the whole single-series pipeline on a 10^7-sample series (target <= 1 s).

The autocorrelation was most of it (1.63 of 1.89 s, issue 24): a zero-padded FFT of 2n
points for all n/2 lags, of which the correlation-time fit reads the first few tens.
``analysis.correlation.initial_decay`` computes only the lags up to the decay (by blocks of
short FFTs), and the benchmark times both ways in one process, alternated, and checks they
give the same t_c.

Run:  python benchmarks/bench_analysis.py [--samples 1e7] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from analysis import avalanches, correlation, spectra, stats
from analysis.pipeline import summarize
from spring_model.model import SpringModel, simulate
from spring_model.thresholds import Exponential


def _best(job, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = job()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=float, default=1e7)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n = int(args.samples)
    model = SpringModel(n=10, k0=1.0, v=1.0, thresholds=Exponential(1.0))
    series = simulate(model, duration=(n - 1) * 0.01, sample_dt=0.01, seed=1).series
    f, dt = series.force, series.dt
    parts = {
        "moments + P(F)": lambda: (stats.moments(f), stats.force_distribution(f, scaled=True)),
        "Welch spectrum": lambda: spectra.power_spectrum(f, dt),
        "C(t) all n/2 lags + t_c": lambda: correlation.correlation_time(
            correlation.autocorrelation(f, dt)
        ),
        "C(t) to its decay + t_c": lambda: correlation.correlation_time(
            correlation.initial_decay(f, dt)
        ),
        "avalanches + build-ups": lambda: [
            avalanches.rate_peak(avalanches.find_avalanches(f, dt, kind=k))
            for k in ("release", "buildup")
        ],
    }
    best: dict[str, float] = {}
    fits = {}
    for _ in range(args.repeats):  # alternated, so load drifts hit every part alike
        for name, job in parts.items():
            t, out = _best(job, 1)
            best[name] = min(best.get(name, np.inf), t)
            fits[name] = out
    for name, t in best.items():
        print(f"{name:>24}: {t:6.2f} s")
    full, fast = fits["C(t) all n/2 lags + t_c"], fits["C(t) to its decay + t_c"]
    ratio = best["C(t) all n/2 lags + t_c"] / best["C(t) to its decay + t_c"]
    print(
        f"{'speed-up of C(t) + t_c':>24}: {ratio:6.1f}x"
        f"  (t_c {full.t_c:.10g} s against {fast.t_c:.10g} s, "
        f"relative difference {abs(fast.t_c / full.t_c - 1):.1e})"
    )
    t, _ = _best(lambda: summarize(series), args.repeats)
    print(
        f"{'whole pipeline':>24}: {t:6.2f} s for {f.size:.3g} samples (best of "
        f"{args.repeats}; target <= 1 s)"
    )


if __name__ == "__main__":
    main()
