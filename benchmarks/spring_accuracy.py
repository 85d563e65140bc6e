"""Spring model: error against cost, exact event-driven vs the time-stepped loop.

Model: n = 10 springs, k0 v = 1 N/s, exponential thresholds of mean 1 N, sampled every 0.01 s.
Its stationary statistics are known exactly: <F> = n E[g^2] / (2 E[g]) = 10 N
(:func:`spring_model.theory.mean_force`); one spring's force is exponential with mean 1 N
(:func:`spring_model.theory.single_spring_density`), so F is Gamma(n = 10, 1 N): std = sqrt(10) N
and P(F/<F>) is Gamma(10, 1/10).  Every point is one run (method, substeps, simulated duration);
its errors are against these exact values, its noise is the block standard error of the run's own
mean (50 blocks) and, for the KS distance, 0.87 / sqrt(n_eff) with n_eff = (std / SE(mean))^2
(the median KS distance of an exact sample of n_eff independent values).  Both methods draw the
thresholds from the same per-spring streams, so a stepped run and the exact run of the same seed
and duration share their noise: ``paired_mean_err`` = <F_stepped - F_exact> isolates the
discretisation bias, with the block standard error of that difference as its noise.
Cost is CPU time of this process (``time.process_time``), robust to a shared machine.

Writes ``OUT/spring_accuracy.csv`` and ``OUT/spring_accuracy.png`` (error / noise and absolute
error against CPU cost per simulated second, Pareto front of the absolute errors marked).
Usage:  python benchmarks/spring_accuracy.py [--out out/spring_accuracy]   (~1 min)
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np
from scipy import stats as sps

from spring_model import theory
from spring_model.model import SpringModel, simulate
from spring_model.stepped import simulate_stepped
from spring_model.thresholds import Exponential

MODEL = SpringModel(n=10, k0=1.0, v=1.0, thresholds=Exponential(1.0))
DT = 0.01
#: (method, substeps, duration [s]); the stepped loop costs ~25 us per step.
GRID = [
    ("exact", 0, 200.0),
    ("exact", 0, 2000.0),
    ("exact", 0, 20000.0),
    ("exact", 0, 1e5),
    ("stepped", 1, 200.0),
    ("stepped", 1, 2000.0),
    ("stepped", 3, 200.0),
    ("stepped", 3, 1000.0),
    ("stepped", 10, 200.0),
    ("stepped", 10, 500.0),
    ("stepped", 30, 100.0),
    ("stepped", 100, 30.0),
]


def block_error(x: np.ndarray, blocks: int = 50) -> float:
    """Standard error [N] of the mean from ``blocks`` contiguous block means."""
    means = x[: x.size // blocks * blocks].reshape(blocks, -1).mean(axis=1)
    return float(means.std(ddof=1) / math.sqrt(blocks))


def point(method: str, substeps: int, duration: float) -> dict:
    """Run one point; return cost, values, errors and noise."""
    start = time.process_time()
    exact = simulate(MODEL, duration=duration, sample_dt=DT, seed=1).series.force
    f = exact
    if method == "stepped":
        start = time.process_time()
        f = simulate_stepped(
            MODEL, duration=duration, sample_dt=DT, substeps=substeps, seed=1
        ).force
    wall = time.process_time() - start
    paired = f - exact  # same threshold streams: the common noise cancels
    mean, std = theory.mean_force(MODEL), math.sqrt(MODEL.n) * 1.0
    se = block_error(f)
    n_eff = (f.std() / se) ** 2
    ks = float(sps.kstest(f / f.mean(), sps.gamma(MODEL.n, scale=1.0 / MODEL.n).cdf).statistic)
    # std of a std estimate from n_eff values of a Gamma(10) variable: ~ std sqrt((kurt-1)/4n)
    std_noise = std * math.sqrt((3 + 6 / MODEL.n - 1) / (4 * n_eff))
    return {
        "method": method,
        "substeps": substeps,
        "duration_s": duration,
        "cpu_s": wall,
        "cost_s_per_s": wall / duration,
        "mean": f.mean(),
        "mean_err": f.mean() - mean,
        "mean_noise": se,
        "mean_err_over_noise": abs(f.mean() - mean) / se,
        "std": f.std(),
        "std_err": f.std() - std,
        "std_noise": std_noise,
        "std_err_over_noise": abs(f.std() - std) / std_noise,
        "ks": ks,
        "ks_noise": 0.87 / math.sqrt(n_eff),
        "ks_over_noise": ks * math.sqrt(n_eff) / 0.87,
        "paired_mean_err": float(paired.mean()),
        "paired_noise": block_error(paired) if np.any(paired) else 0.0,
    }


def pareto(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Mask of the points no other point beats in both cost and error."""
    return np.array(
        [
            not np.any((cost <= c) & (err <= e) & ((cost < c) | (err < e)))
            for c, e in zip(cost, err, strict=False)
        ]
    )


def chart(rows: list[dict], path: Path) -> Path:
    """|error| against cost per simulated second, one panel per observable; returns ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(17, 4.2), constrained_layout=True)
    cost = np.array([r["cost_s_per_s"] for r in rows])
    panels = [
        ("mean_err", "mean_noise", "<F> [N]"),
        ("std_err", "std_noise", "std(F) [N]"),
        ("ks", "ks_noise", "KS of P(F/<F>) [-]"),
    ]
    for ax, (key, noise, name) in zip(axes, panels, strict=False):
        err = np.array([abs(r[key]) for r in rows])
        for m, c in (("exact", "C0"), ("stepped", "C1")):
            sel = np.array([r["method"] == m for r in rows])
            ax.errorbar(
                cost[sel],
                err[sel],
                yerr=[r[noise] for r in rows if r["method"] == m],
                fmt="o",
                color=c,
                label=m,
                capsize=2,
            )
        for r, x, y in zip(rows, cost, err, strict=False):
            tag = f"{r['duration_s']:g}s" + (f",{r['substeps']}sub" if r["substeps"] else "")
            ax.annotate(tag, (x, y), fontsize=6, xytext=(3, 2), textcoords="offset points")
        front = pareto(cost, err)
        order = np.argsort(cost[front])
        ax.plot(cost[front][order], err[front][order], "k--", lw=1, label="Pareto front")
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="cost [CPU s per simulated s]",
            ylabel=f"|error| of {name} (bars: noise)",
        )
    st = [r for r in rows if r["method"] == "stepped"]
    ax = axes[3]
    ax.errorbar(
        [r["cost_s_per_s"] for r in st],
        [abs(r["paired_mean_err"]) for r in st],
        yerr=[r["paired_noise"] for r in st],
        fmt="o",
        color="C1",
        capsize=2,
    )
    sub = np.array(sorted({r["substeps"] for r in st}))
    ax.plot(
        [min(r["cost_s_per_s"] for r in st if r["substeps"] == k) for k in sub],
        MODEL.n * MODEL.k0 * MODEL.v * DT / sub / 2,
        "k:",
        label="n k0 v dt / 2",
    )
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="cost [CPU s per simulated s]",
        ylabel="|<F_stepped - F_exact>| [N], same seed",
    )
    ax.legend(fontsize=7)
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/spring_accuracy"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = [point(*p) for p in GRID]
    with open(args.out / "spring_accuracy.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(
            f"{r['method']:>7} sub={r['substeps']:>3} T={r['duration_s']:>7g} s: "
            f"{r['cost_s_per_s']:.2e} s/s  <F> err {r['mean_err']:+.4f} +- {r['mean_noise']:.4f}"
            f"  std err {r['std_err']:+.4f} +- {r['std_noise']:.4f}  KS {r['ks']:.4f} "
            f"(noise {r['ks_noise']:.4f})  paired {r['paired_mean_err']:+.4f} +- "
            f"{r['paired_noise']:.4f}"
        )
    print(f"wrote {chart(rows, args.out / 'spring_accuracy.png')}")


if __name__ == "__main__":
    main()
