"""Coverage of the simulated calibration's 95 % intervals on model truth (printed, not asserted).

50 seeds of the spring-failure model with known parameters (n = 6, k0 = 4 N/m, exponential
thresholds of mean 10 mN above f0 = 2 mN), read through the paper cell's gauge (4.97 g,
1000 N/m, zeta 0.5) and sampled as the DEM is (0.09 mm at 11.3 mm/s), one series of 3000
samples each, are calibrated by :func:`spring_model.simulated.calibrate_by_simulation`; the
script prints how often each true parameter lies inside its stated 95 % interval.  A correct
interval covers in ~95 % of seeds (>= 45 of 50 at 4 % risk).  Measured 2026-12-21 on the
first 13 seeds: n 13/13, f0 13/13, m 11/13, k_eff 8/13 -- the sandwich intervals of k_eff and
m are too narrow (docs/spring_model.md).  ~10 s of CPU per seed.

Run: ``.venv/bin/python benchmarks/calibration_coverage.py [SEEDS]``.
"""

import sys
import warnings

from analysis.gauge import Gauge
from spring_model.model import SpringModel, simulate
from spring_model.simulated import calibrate_by_simulation
from spring_model.thresholds import Exponential

GAUGE = Gauge(4.97e-3, 1000.0, 0.5)
V = 11.3e-3
DT = 0.09e-3 / V
TRUTH = SpringModel(n=6, k0=4.0, v=V, f0=2e-3, thresholds=Exponential(0.01, offset=2e-3))


def main(seeds: int = 50) -> None:
    truth = {"n": TRUTH.n, "k_eff": TRUTH.k_eff, "mean_excess": 0.01}
    hits = dict.fromkeys(truth, 0)
    for seed in range(seeds):
        run = simulate(TRUTH, duration=2999 * DT, sample_dt=DT, seed=1000 + seed, gauge=GAUGE)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            fit = calibrate_by_simulation([run.series], gauge=GAUGE, reps=2, seed=seed)
        for name, value in truth.items():
            lo, hi = fit.parameters[name].interval
            hits[name] += lo <= value <= hi
        print(f"seed {seed}: " + ", ".join(f"{k} {v}/{seed + 1}" for k, v in hits.items()))
    print("coverage: " + ", ".join(f"{k} {v / seeds:.0%}" for k, v in hits.items()))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 50)
