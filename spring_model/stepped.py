"""A straightforward time-stepped loop for the spring model: the baseline of the benchmarks.

This is the method the event-driven :func:`spring_model.model.simulate` replaces.  Each step
of length ``sample_dt / substeps`` loads every spring by ``k0 v dt`` and resets those whose
force has reached their threshold to age zero at the step's end.  The load a spring picked up
between its true failure and the step boundary (on average ``k0 v dt / 2``) is thrown away, so
the mean force is biased by about ``-n k0 v dt / 2``; this is the error the exact method
removes.  The loop runs
in Python, one iteration per step, vectorised over springs only.
"""

from __future__ import annotations

import math

import numpy as np

from analysis.series import ForceSeries

from .model import SpringModel


def simulate_stepped(
    model: SpringModel,
    *,
    duration: float,
    sample_dt: float,
    substeps: int = 1,
    seed: int = 0,
    burn_in: float | None = None,
) -> ForceSeries:
    """Time-stepped simulation [N vs s] on the same grid and seeds as ``simulate``.

    Thresholds are drawn from the same per-spring streams (children of
    ``SeedSequence(seed)``), one at a time.
    """
    n, kv, dt = model.n, model.k0 * model.v, sample_dt / substeps
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n)]
    draw = [lambda r=r: float(model.thresholds.sample(r, 1, model.f0)[0]) for r in rngs]
    g = np.array([d() for d in draw])
    age = np.zeros(n)
    burn = 10.0 * model.mean_interval() if burn_in is None else burn_in
    n_burn = int(round(burn / dt))
    n_samples = int(math.floor(duration / sample_dt + 1e-9)) + 1
    out = np.empty(n_samples)
    decay = model.decay
    b = None
    if decay is not None:
        scale_mean = model.thresholds.mean(model.f0)
    for step in range(n_burn + (n_samples - 1) * substeps + 1):
        if step >= n_burn and (step - n_burn) % substeps == 0:
            out[(step - n_burn) // substeps] = n * model.f0 + kv * age.sum()
        age += dt
        limit = g
        if decay is not None:
            b = decay.amplitude * (g if decay.mode == "multiplicative" else scale_mean)
            limit = g - b * np.log1p(age / decay.tau1)
        for i in np.flatnonzero(model.f0 + kv * age >= limit):
            age[i] = 0.0
            g[i] = draw[i]()
    t = np.arange(n_samples) * sample_dt
    return ForceSeries(
        t,
        out,
        model.v,
        "model",
        {
            **model.as_dict(),
            "method": f"time-stepped, {substeps} substeps",
            "sample_dt": sample_dt,
            "duration": duration,
            "seed": seed,
        },
    )
