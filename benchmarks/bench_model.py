"""Spring model: exact event-driven simulation against a straightforward time-stepped loop.

Prints wall times, their ratio, and the error of each method's <F> against the exact
renewal-theory mean.  Run:  python benchmarks/bench_model.py [--samples 1e7]

The time-stepped loop is run over a shorter span (``--stepped-samples``) and its cost scaled
linearly to the full length -- it is one Python iteration per step, so its cost is linear in
the number of steps by construction; the scaling is stated in the output.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from spring_model import theory
from spring_model.model import SpringModel, simulate
from spring_model.stepped import simulate_stepped
from spring_model.thresholds import Exponential


def block_error(x: np.ndarray, blocks: int = 50) -> float:
    means = x[: x.size // blocks * blocks].reshape(blocks, -1).mean(axis=1)
    return float(means.std(ddof=1) / np.sqrt(blocks))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=float, default=1e7)
    ap.add_argument("--stepped-samples", type=float, default=5e5)
    args = ap.parse_args()
    n_samples = int(args.samples)
    # 10 springs, k0 v = 1 N/s, exponential thresholds of mean 1 N: mean cycle 1 s, so 1e7
    # samples at dt = 0.01 s hold 1e6 failures (the size).
    model = SpringModel(n=10, k0=1.0, v=1.0, thresholds=Exponential(1.0))
    dt = 0.01
    exact_mean = theory.mean_force(model)

    walls = []
    for _ in range(3):  # best of three: the first call also pays for page-faulting 0.2 GB
        t = time.perf_counter()
        run = simulate(model, duration=(n_samples - 1) * dt, sample_dt=dt, seed=1)
        walls.append(time.perf_counter() - t)
    t_exact = min(walls)
    f = run.series.force
    print(
        f"event-driven: {f.size:.3g} samples, {run.failures.time.size:.3g} failures, "
        f"{t_exact:.2f} s wall (best of 3; all: {', '.join(f'{w:.2f}' for w in walls)})"
    )
    print(
        f"  <F> = {f.mean():.5f} N, exact {exact_mean:.5f} N, error "
        f"{f.mean() - exact_mean:+.2e} N (statistical error {block_error(f):.1e} N)"
    )

    n_short = int(args.stepped_samples)
    sigma = block_error(f)
    per_step = {}
    for substeps in (1, 10):
        t = time.perf_counter()
        s = simulate_stepped(
            model, duration=(n_short - 1) * dt, sample_dt=dt, substeps=substeps, seed=1
        )
        wall = time.perf_counter() - t
        scaled = wall * n_samples / n_short
        bias = s.force.mean() - exact_mean
        print(
            f"time-stepped, step = dt/{substeps}: {wall:.2f} s for {n_short:.2g} samples -> "
            f"{scaled:.1f} s scaled to {n_samples:.2g}; <F> error {bias:+.2e} N "
            f"(statistical {block_error(s.force):.1e} N; expected bias ~ -n k0 v step/2 = "
            f"{-10 * dt / substeps / 2:.1e} N)"
        )
        print(f"  speed-up of event-driven: {scaled / t_exact:.0f}x")
        per_step[substeps] = wall / (n_short * substeps)
    # Equal accuracy: the loop's bias n k0 v h / 2 must not exceed the exact run's own
    # statistical error sigma, i.e. h <= 2 sigma / (n k0 v).
    need = int(np.ceil(model.n * model.k0 * model.v * dt / (2 * sigma)))
    cost = per_step[10] * n_samples * need
    print(
        f"equal accuracy (|bias| <= statistical error {sigma:.1e} N) needs step <= dt/{need}: "
        f"time-stepped ~{cost:.0f} s vs event-driven {t_exact:.2f} s -> "
        f"{cost / t_exact:.0f}x"
    )


if __name__ == "__main__":
    main()
