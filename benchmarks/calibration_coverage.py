"""Coverage of the simulated calibration's 95 % intervals on model truth (printed, not asserted).

50 seeds of the spring-failure model with known parameters (n = 6, k0 = 4 N/m, exponential
thresholds of mean 10 mN above f0 = 2 mN), read through the paper cell's gauge (4.97 g,
1000 N/m, zeta 0.5) and sampled as the DEM is (0.09 mm at 11.3 mm/s), one series of 3000
samples each, are calibrated by :func:`spring_model.simulated.calibrate_by_simulation`; the
script prints how often each true parameter lies inside its stated 95 % interval, and the
median interval half-width over the truth. A correct interval covers in ~95 % of seeds (>= 45
of 50 at 4 % risk; the slow test ``test_interval_coverage_on_known_truth`` asserts that).
Measured 2026-12-21 on seeds 0 .. 35: covered n 35/36, k_eff 36/36, m 36/36, f0 35/36;
half-widths k_eff 0.21, m 0.28 of the truth; the sandwich intervals at the chosen n alone had
covered k_eff in 26/36 and m in 30/36 (docs/spring_model.md). ~18 s of CPU per seed.

Run: ``.venv/bin/python benchmarks/calibration_coverage.py [SEEDS [FIRST]]`` (seeds FIRST ..
FIRST + SEEDS - 1; 50 from 0 by default).
"""

import statistics
import sys
import time
import warnings

from analysis.gauge import Gauge
from spring_model.model import SpringModel, simulate
from spring_model.simulated import calibrate_by_simulation
from spring_model.thresholds import Exponential

GAUGE = Gauge(4.97e-3, 1000.0, 0.5)
V = 11.3e-3
DT = 0.09e-3 / V
TRUTH = SpringModel(n=6, k0=4.0, v=V, f0=2e-3, thresholds=Exponential(0.01, offset=2e-3))


def main(seeds: int = 50, first: int = 0) -> None:
    truth = {"n": TRUTH.n, "k_eff": TRUTH.k_eff, "mean_excess": 0.01, "f0": 2e-3}
    hits = dict.fromkeys(truth, 0)
    width = {k: [] for k in truth}
    for i, seed in enumerate(range(first, first + seeds)):
        run = simulate(TRUTH, duration=2999 * DT, sample_dt=DT, seed=1000 + seed, gauge=GAUGE)
        t = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            fit = calibrate_by_simulation([run.series], gauge=GAUGE, reps=2, seed=seed)
        cpu = time.process_time() - t
        for name, value in truth.items():
            lo, hi = fit.parameters[name].interval
            hits[name] += lo <= value <= hi
            width[name].append((hi - lo) / (2 * value))
        print(
            f"seed {seed} ({cpu:.0f} s CPU, n over {min(fit.along_n)}..{max(fit.along_n)}): "
            + ", ".join(f"{k} {v}/{i + 1}" for k, v in hits.items()),
            flush=True,
        )
    print("coverage: " + ", ".join(f"{k} {v / seeds:.0%}" for k, v in hits.items()))
    print(
        "median half-width / truth: "
        + ", ".join(f"{k} {statistics.median(v):.2f}" for k, v in width.items())
    )


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
