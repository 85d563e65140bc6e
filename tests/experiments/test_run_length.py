"""The run-length and stationarity prose of the friction and packing sections, on ramps."""

import re
from pathlib import Path

import numpy as np

from analysis.runfile import write_series
from analysis.series import ForceSeries
from experiments.comparison.run_points import RunPoint
from experiments.results.friction import run_length_text
from experiments.results.packing import stationarity_text

SPEED, DT, DURATION = 0.01, 0.1, 40.0  # m/s, s, s: 0.40 m of drive, 400 samples


def ramp_point(tmp: Path, name: str, scale: float, scene: dict, seed: int) -> RunPoint:
    """A run whose force ramps linearly from 0.8 to 1.2 times ``scale`` [N] over the drive."""
    t = np.arange(0, DURATION, DT)
    f = scale * (0.8 + 0.4 * t / DURATION)
    path = write_series(tmp / f"{name}.h5", ForceSeries(t, f, speed=SPEED, source="test"))
    record = {"scene": scene, "seed": seed, "summary": {"mean": float(f.mean())}}
    return RunPoint("friction", name, "ok", record, path, 0.0)


def test_a_ramp_gives_its_analytic_window_thirds_and_refit(tmp_path):
    # <F> = A mu_b ramped 0.8 -> 1.2 over 0.40 m.  Over the first 0.14 m (35 % of the run) the
    # ramp averages 0.8 + 0.4 * 0.175 = 0.87 of the whole; the thirds average 0.8667, 1.0000,
    # 1.1333.  Whole-run means cross the target at mu_b = 0.35 (A = target / 0.35); the
    # window's means cross where 0.87 A mu = A 0.35, at mu_b = 0.35 / 0.87 = 0.4023 (a power
    # law with exponent 1 is interpolated exactly in log-log).  Tolerances: sampling (400
    # samples, the window is 140 of them) shifts the window mean by < 1e-3.
    from analysis.series import GF
    from experiments.results.friction import PAPER_REFERENCE_GF

    amp = PAPER_REFERENCE_GF * GF / 0.35
    mus = (0.3, 0.35, 0.4, 0.45)
    done = [
        ramp_point(tmp_path, f"m{m}_s{s}", amp * m, {"friction": {"substrate": m}}, s)
        for m in mus
        for s in (1, 2)
    ]
    mu = np.array([p.value("friction.substrate") for p in done])
    seeds = np.array([p.record["seed"] for p in done])
    text = run_length_text(done, mu, seeds)
    assert "<F> is 0.87" in text
    thirds = re.search(r"thirds of the run: ([^;]*) of the whole", text).group(1)
    values = [float(v.split(" ± ")[0]) for v in thirds.split(", ")]
    # 400 samples split 134/133/133: each third's mean moves by < 0.4 / 400 = 1e-3 per sample
    # of imbalance, so 2e-3 covers it
    np.testing.assert_allclose(values, [0.8 + 0.4 / 6, 1.0, 1.2 - 0.4 / 6], atol=2e-3)
    assert "still changing" in text
    assert "mu_b = 0.40" in text  # 0.4023 to the page's three digits: 0.402 or 0.403


def test_a_flat_run_levels_off_in_every_band(tmp_path):
    # a constant force at a different level per run (the limit case): every third equals the
    # whole mean exactly, last minus middle is 0 +- 0, so every band must read "levels off"
    done = []
    for k, g in enumerate((0.58, 0.60, 0.62, 0.64, 0.68, 0.70, 0.72, 0.70, 0.76, 0.78, 0.8, 0.8)):
        t = np.arange(0, DURATION, DT)
        f = np.full(t.size, 0.01 * (k + 1))
        path = write_series(tmp_path / f"p{k}.h5", ForceSeries(t, f, speed=SPEED, source="t"))
        record = {
            "scene": {"disks": {"packing_fraction": g}},
            "seed": k,
            "summary": {"mean": float(f.mean())},
        }
        done.append(RunPoint("packing", f"p{k}", "ok", record, path, 0.0))
    text = stationarity_text(done)
    assert text.count("(levels off)") == 3
    assert "still changing" not in text
