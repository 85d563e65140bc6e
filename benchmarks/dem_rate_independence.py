"""Rate independence of the DEM drag statistics in displacement units.

Runs the small scene at drive frequencies f and f/2 (same dt, same seed, same plate displacement)
and compares, in displacement units: mean and standard deviation of the gauge force, the
distribution of F/<F>, and the force autocorrelation length.  Errors are block-bootstrap
standard errors (blocks of 4 correlation lengths).  The inertial number of each run is printed.

Usage: python benchmarks/dem_rate_independence.py [--frequency 0.0025] [--revolutions 0.5]
       [--out DIR]   (about 15 min on one core with the defaults)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from analysis.readers import read_series
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from dem_cell.timescales import inertial_number


def correlation_length(force: np.ndarray, dx: float) -> float:
    """Displacement [m] at which the force autocorrelation first drops below 1/e."""
    f = force - force.mean()
    n = f.size
    spec = np.fft.rfft(f, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:n]
    acf /= acf[0]
    below = np.flatnonzero(acf < np.exp(-1))
    return float(below[0] * dx) if below.size else float(n * dx)


def block_stats(force: np.ndarray, block: int, rng: np.random.Generator, n_boot: int = 400):
    """Mean, std and their block-bootstrap standard errors."""
    nb = force.size // block
    blocks = force[: nb * block].reshape(nb, block)
    picks = rng.integers(0, nb, size=(n_boot, nb))
    means = blocks[picks].reshape(n_boot, -1).mean(axis=1)
    stds = blocks[picks].reshape(n_boot, -1).std(axis=1)
    return force.mean(), means.std(), force.std(), stds.std()


def analyse(path: Path, scene) -> dict:
    s = read_series(path)
    x = s.extra["plate_angle"] * scene.tracer.orbit_radius
    keep = x > 2 * scene.disks.diameters[1]  # drop the start-up transient (first two diameters)
    force = s.force[keep]
    dx = float(np.median(np.diff(x)))
    corr = correlation_length(force, dx)
    block = max(1, int(4 * corr / dx))
    m, dm, sd, dsd = block_stats(force, block, np.random.default_rng(0))
    hist, edges = np.histogram(force / m, bins=np.linspace(0, 3, 13), density=True)
    return {
        "f": scene.drive.frequency,
        "v": scene.speed,
        "mean": m,
        "mean_err": dm,
        "std": sd,
        "std_err": dsd,
        "corr_length": corr,
        "I": inertial_number(scene, m),
        "hist": hist.tolist(),
        "edges": edges.tolist(),
        "samples": int(force.size),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frequency", type=float, default=0.0025)
    parser.add_argument("--revolutions", type=float, default=0.5)
    parser.add_argument("--out", type=Path, default=Path("out/rate"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    results = []
    for f in (args.frequency, args.frequency / 2):
        scene = load_scene(
            None,
            [
                f"drive.frequency_hz={f}",
                f"run.revolutions={args.revolutions}",
                f"output.sample_interval_s={0.01 * 0.0025 / f:.6g}",
                "output.snapshot_interval_s=0",
            ],
        )
        path = args.out / f"rate_{f:g}.h5"
        if not path.exists():
            run_scene(scene, path)
        results.append(analyse(path, scene))
        r = results[-1]
        print(
            f"f = {f:g} Hz (v = {1e3 * r['v']:.3g} mm/s, I = {r['I']:.2g}): <F> = "
            f"{1e3 * r['mean']:.2f} +- {1e3 * r['mean_err']:.2f} mN, std = {1e3 * r['std']:.2f} "
            f"+- {1e3 * r['std_err']:.2f} mN, corr. length = {1e3 * r['corr_length']:.2f} mm, "
            f"{r['samples']} samples",
            flush=True,
        )
    a, b = results
    for key in ("mean", "std"):
        z = (a[key] - b[key]) / np.hypot(a[key + "_err"], b[key + "_err"])
        print(f"{key}: ratio {a[key] / b[key]:.3f}, difference {z:+.2f} standard errors")
    print(f"correlation length ratio {a['corr_length'] / b['corr_length']:.3f}")
    (args.out / "rate_independence.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
