"""Calibration by simulation: its cost on one DEM-sized condition and its accuracy on model truth.

Two measurements (printed, not asserted), on the model read through the paper cell's gauge
(4.97 g moving, 1000 N/m, damping ratio 0.5) and sampled like the DEM (every 0.09 mm of drive at
11.3 mm/s):

1. Cost: calibrating one condition -- 3 series of the DEM's length (40 cm of drive, 4445
   samples each) -- in CPU seconds of this process (target <= 120 s).
2. Accuracy: the relative error of every parameter on one series of 10^5 samples of model truth
   (target: every identifiable parameter within 10 %), with the stated standard errors and 95 %
   intervals (those of k_eff, m and f0 joined over n's interval; the coverage of the intervals
   is ``calibration_coverage.py``).

Run: ``.venv/bin/python benchmarks/bench_calibration.py``.
"""

from __future__ import annotations

import time
import warnings

from analysis.gauge import Gauge
from spring_model.model import SpringModel, simulate
from spring_model.simulated import calibrate_by_simulation
from spring_model.thresholds import Exponential

GAUGE = Gauge(4.97e-3, 1000.0, 0.5)
V = 11.3e-3
DT = 0.09e-3 / V
TRUTH = SpringModel(n=8, k0=3.0, v=V, f0=2e-3, thresholds=Exponential(0.01, offset=2e-3))
VALUES = {"n": 8, "k_eff": 24.0, "mean_excess": 0.01, "f0": 2e-3}


def observed(samples: int, count: int, seed: int):
    return [
        simulate(
            TRUTH, duration=(samples - 1) * DT, sample_dt=DT, seed=seed + i, gauge=GAUGE
        ).series
        for i in range(count)
    ]


def fit(obs, label: str) -> None:
    t = time.process_time()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        r = calibrate_by_simulation(obs, gauge=GAUGE)
    cpu = time.process_time() - t
    print(f"{label}: {cpu:.1f} s CPU, {r.evaluations} simulations, Q = {r.objective:.3g}")
    for name, p in r.parameters.items():
        err = (p.value - VALUES[name]) / VALUES[name]
        print(
            f"  {name:12s} {p.value:.4g} +- {p.stderr:.2g} (95 % {p.interval[0]:.4g} .. "
            f"{p.interval[1]:.4g}); truth {VALUES[name]:g}, error {100 * err:+.1f} %"
        )
    print(f"  trade-offs: {r.trade_offs}")
    print(f"  k_eff, m, f0 intervals joined over n = {min(r.along_n)} .. {max(r.along_n)}")
    for w in caught:
        print(f"  warning: {w.message}")


if __name__ == "__main__":
    fit(observed(4445, 3, 100), "one condition, 3 x 4445 samples")
    fit(observed(100_000, 1, 200), "model truth, 1 x 1e5 samples")
