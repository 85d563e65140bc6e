"""Speed against accuracy of the DEM: a fine reference, its convergence, a grid of cheaper settings.

``dragcell accuracy SCENE.toml --out DIR`` runs the scene (same seed, hence the same prepared
packing) at every numerical setting of :data:`POINTS` over the same plate displacement, and
writes ``DIR/accuracy.csv`` (one row per setting) and ``DIR/accuracy.png`` (one panel per
observable: error / noise against cost per simulated displacement, Pareto front marked).
Cost is the CPU time of the run's process (pymunk steps on one thread), so that a shared machine
does not distort it.

Observables, after a start-up transient: mean <F> and std(F) of the gauge force, the KS distance
of P(F/<F>) to the reference's, the correlation length dx_c = v t_c (exponential fit of the
autocorrelation), the high-frequency spectral exponent in ``BAND`` (below the gauge resonance
f0 = 24.9 Hz, above 1/t_c ~ 0.4 Hz) and the mean contact overlap (snapshots every 2 s).

Noise: the spread over the ``REPLICAS`` -- the default setting and three copies whose slop
differs by 1e-5..3e-5 of itself, numerically nothing, but the dynamics are chaotic, so each is an
independent realisation from the same packing.  The noise of a *difference* of two runs is
sqrt(2) x their standard deviation; for the KS distance, the mean KS distance between two
replicas.  Without replicas (``--points`` subset) it falls back to block estimates from the
reference (``BLOCKS`` contiguous blocks; the standard error of a full run's observable is
std(blocks) / sqrt(BLOCKS); KS: the distance between the reference's halves / sqrt(2)); those
are also written (``*_block_noise``) and come out ~2x smaller than the replica spread on 3 cm
of drive: neighbouring blocks are not independent.  The statistics are chaotic: runs at
different settings are independent realisations, never compared trajectory by trajectory.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import h5py
import numpy as np

from analysis import correlation, spectra, stats
from analysis.errors import InputError
from analysis.io import read_series

#: Numerical settings: label -> overrides.  "reference" is the fine run; "check" refines it once
#: more (its distance from the reference must be within noise: the reference is converged).
POINTS: dict[str, list[str]] = {
    "reference": ["solver.dt_s=5e-4", "solver.iterations=40", "solver.slop_fraction=1e-4"],
    "check": ["solver.dt_s=2.5e-4", "solver.iterations=40", "solver.slop_fraction=1e-4"],
    "default": [],
    "dt5e-4": ["solver.dt_s=5e-4"],
    "dt2e-3": ["solver.dt_s=2e-3"],
    "dt3e-3": ["solver.dt_s=3e-3"],
    "it10": ["solver.iterations=10"],
    "it5": ["solver.iterations=5"],
    "dt2e-3_it10": ["solver.dt_s=2e-3", "solver.iterations=10"],
    "it40": ["solver.iterations=40"],
    "slop1e-2": ["solver.slop_fraction=1e-2"],
    "corr0.5": ["solver.overlap_correction=0.5"],
    # replicas: the default with a change of 1e-5..3e-5 in the slop, numerically nothing, but
    # enough for the chaotic dynamics to give independent realisations from the same packing
    "replica1": ["solver.slop_fraction=1.00001e-3"],
    "replica2": ["solver.slop_fraction=1.00002e-3"],
    "replica3": ["solver.slop_fraction=1.00003e-3"],
    # replicas of the reference and of it40: is the reference's own spread that of the default?
    "reference_r1": ["solver.dt_s=5e-4", "solver.iterations=40", "solver.slop_fraction=1.00001e-4"],
    "reference_r2": ["solver.dt_s=5e-4", "solver.iterations=40", "solver.slop_fraction=1.00002e-4"],
    "it40_r1": ["solver.iterations=40", "solver.slop_fraction=1.00001e-3"],
    "check_r1": ["solver.dt_s=2.5e-4", "solver.iterations=40", "solver.slop_fraction=1.00001e-4"],
}
#: Families of replicas: mean and standard error of each observable over the family.
FAMILIES = {"default": ("default", "replica1", "replica2", "replica3"),
            "reference": ("reference", "reference_r1", "reference_r2"),
            "check": ("check", "check_r1"), "it40": ("it40", "it40_r1")}
REPLICAS = ("default", "replica1", "replica2", "replica3")
#: Spectral band [Hz]: below f0/3 (gauge resonance 24.9 Hz) and above 1/t_c (~0.4 Hz).
BAND = (1.0, 8.0)
BLOCKS = 4
OBSERVABLES = ("mean", "std", "ks", "dx_c", "psd_exponent", "mean_overlap")
UNITS = {"mean": "N", "std": "N", "ks": "-", "dx_c": "m", "psd_exponent": "-",
         "mean_overlap": "m"}


def run_point(scene_path, label: str, overrides: list[str], out_dir: Path,
              displacement_cm: float) -> Path:
    """Run one setting (cached: an existing complete file is reused); return the run file."""
    from .runner import run_scene
    from .scene import load_scene

    path = out_dir / f"{label}.h5"
    if path.exists():
        return path
    extra = [f"run.displacement_cm={displacement_cm}", "output.snapshot_interval_s=2.0"]
    scene = load_scene(scene_path, [*overrides, *extra])
    start = time.process_time()  # CPU seconds: robust to a shared machine (pymunk is serial)
    run_scene(scene, path)
    with h5py.File(path, "a") as h5:
        h5.attrs["accuracy_cpu_s"] = time.process_time() - start
    return path


def observables(force: np.ndarray, dt: float, speed: float) -> dict[str, float]:
    """<F>, std, dx_c [m] and spectral exponent in :data:`BAND` of one force segment [N]."""
    tc = correlation.correlation_time(correlation.autocorrelation(force, dt)).t_c
    fit = spectra.spectral_exponent(spectra.power_spectrum(force, dt), BAND)
    return {"mean": float(force.mean()), "std": float(force.std()),
            "dx_c": float(tc * speed), "psd_exponent": float(fit.exponent)}


def read_point(path: Path, transient_m: float) -> dict:
    """Force after the transient, observables, mean contact overlap and cost of one run file."""
    s = read_series(path)
    x = s.extra["plate_angle"] * _tracer_radius(path)
    force = s.force[x > transient_m]
    obs = observables(force, s.dt, s.speed)
    with h5py.File(path, "r") as h5:
        meta = json.loads(h5.attrs["run_metadata"])
        snaps = h5["snapshots"]
        overlaps = [snaps[k]["contact_overlap"][()] for k in snaps
                    if snaps[k].attrs["time"] * s.speed > transient_m]
        wall = float(h5.attrs.get("accuracy_cpu_s", meta["wall_time_s"]))
    ov = np.concatenate(overlaps) if overlaps else np.zeros(0)
    obs["mean_overlap"] = float(ov.mean()) if ov.size else math.nan
    displacement_cm = 100 * float(x[-1])
    return {"force": force, "obs": obs, "wall_s": wall, "steps": meta["steps"],
            "cost_s_per_cm": wall / displacement_cm, "dt": s.dt, "speed": s.speed}


def families(points: dict[str, dict]) -> dict[str, dict[str, tuple[float, float]]]:
    """Mean and standard error of the mean of each observable over each replica family."""
    out = {}
    for name, labels in FAMILIES.items():
        reps = [points[lab]["obs"] for lab in labels if lab in points]
        if len(reps) >= 2:
            out[name] = {k: (float(np.mean([r[k] for r in reps])),
                             float(np.std([r[k] for r in reps], ddof=1) / math.sqrt(len(reps))))
                         for k in reps[0]}
    return out


def replica_noise(points: dict[str, dict]) -> dict[str, float]:
    """Noise of a difference between two runs from the spread of the replicas.

    sqrt(2) x the standard deviation of each observable over the replicas; for the KS distance,
    the mean KS distance between pairs of replicas (itself a difference of two runs).
    """
    reps = [points[r] for r in REPLICAS if r in points]
    out = {k: math.sqrt(2) * float(np.std([p["obs"][k] for p in reps], ddof=1))
           for k in OBSERVABLES if k != "ks"}
    out["ks"] = float(np.mean([ks(a["force"], b["force"]) for i, a in enumerate(reps)
                               for b in reps[i + 1:]]))
    return out


def noise(ref: dict) -> dict[str, float]:
    """Noise [observable units] of the difference of one observable between two runs (blocks).

    Underestimates the replica spread by ~2x on 3 cm of drive (the blocks are not independent).
    """
    blocks = np.array_split(ref["force"], BLOCKS)
    vals = [observables(b, ref["dt"], ref["speed"]) for b in blocks]
    out = {k: math.sqrt(2) * float(np.std([v[k] for v in vals], ddof=1)) / math.sqrt(BLOCKS)
           for k in ("mean", "std", "dx_c", "psd_exponent")}
    half = ref["force"].size // 2
    out["ks"] = ks(ref["force"][:half], ref["force"][half:]) / math.sqrt(2)
    out["mean_overlap"] = math.nan  # set from the check run (no block split of snapshots)
    return out


def ks(a: np.ndarray, b: np.ndarray) -> float:
    """KS distance of P(F/<F>) between two samples."""
    return float(stats.ks_distance(a, b).statistic)


def table(points: dict[str, dict]) -> list[dict]:
    """One row per setting: cost, observables, errors against the reference and error / noise."""
    ref = points["reference"]
    if sum(r in points for r in REPLICAS) >= 3:
        sigma = replica_noise(points)
    else:
        sigma = noise(ref)
        chk = points.get("check")
        if chk is not None:  # overlap noise floor: the refinement step of the reference itself
            sigma["mean_overlap"] = abs(chk["obs"]["mean_overlap"] - ref["obs"]["mean_overlap"])
    block = noise(ref)
    rows = []
    for label, p in points.items():
        row = {"label": label, "overrides": " ".join(POINTS.get(label, [])),
               "cpu_s": p["wall_s"], "steps": p["steps"], "cost_s_per_cm": p["cost_s_per_cm"],
               "cost_ratio": p["cost_s_per_cm"] / points["default"]["cost_s_per_cm"]
               if "default" in points else math.nan}
        for k in OBSERVABLES:
            value = ks(p["force"], ref["force"]) if k == "ks" else p["obs"][k]
            err = value if k == "ks" else value - ref["obs"][k]
            row.update({k: value, f"{k}_err": err, f"{k}_noise": sigma[k],
                        f"{k}_block_noise": block[k],
                        f"{k}_err_over_noise": abs(err) / sigma[k] if sigma[k] > 0 else math.nan})
        rows.append(row)
    return rows


def pareto(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Mask of points no other point beats in both cost and |error| (ties kept)."""
    keep = np.ones(cost.size, bool)
    for i in range(cost.size):
        better = (cost <= cost[i]) & (err <= err[i]) & ((cost < cost[i]) | (err < err[i]))
        keep[i] = not np.any(better)
    return keep


def chart(rows: list[dict], out: Path, title: str) -> Path:
    """Error / noise against cost, one panel per observable, Pareto front joined; returns path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if r["label"] != "reference"]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), constrained_layout=True)
    cost = np.array([r["cost_s_per_cm"] for r in rows])
    for ax, k in zip(axes.flat, OBSERVABLES, strict=False):
        err = np.array([r[f"{k}_err_over_noise"] for r in rows])
        front = pareto(cost, np.nan_to_num(err, nan=np.inf))
        colours = {"default": "C3", "check": "C2"}
        ax.scatter(cost, err, c=[colours.get(r["label"], "C0") for r in rows])
        order = np.argsort(cost[front])
        ax.plot(cost[front][order], err[front][order], "k--", lw=1, label="Pareto front")
        for r, c, e in zip(rows, cost, err, strict=False):
            ax.annotate(r["label"], (c, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":", label="noise (1 sigma); red: default, "
                   "green: check (reference refined)")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("cost [CPU s per cm of plate displacement]")
        ax.set_ylabel(f"|error| / noise ({k})")
        ax.set_title(k + (f", band {BAND[0]:g}-{BAND[1]:g} Hz" if k == "psd_exponent" else ""))
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(title)
    path = out / "accuracy.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_csv(rows: list[dict], path: Path) -> Path:
    """Write the table (SI units; ``*_err_over_noise`` dimensionless)."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def study(scene_path, out: Path, *, labels: list[str] | None = None, displacement_cm: float = 4.0,
          transient_cm: float = 1.0, jobs: int = 1) -> list[dict]:
    """Run (or reuse) every point, then write the CSV table and the chart; returns the rows."""
    labels = labels or list(POINTS)
    unknown = [lab for lab in labels if lab not in POINTS]
    if unknown or "reference" not in labels:
        raise InputError(f"--points {' '.join(labels)}: unknown {unknown} or no 'reference'; "
                         f"choose from {list(POINTS)}")
    out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {lab: pool.submit(run_point, scene_path, lab, POINTS[lab], out, displacement_cm)
                   for lab in labels}
        paths = {lab: f.result() for lab, f in futures.items()}
    points = {lab: read_point(p, transient_cm / 100) for lab, p in paths.items()}
    rows = table(points)
    write_csv(rows, out / "accuracy.csv")
    with open(out / "families.json", "w") as fh:
        json.dump(families(points), fh, indent=1)
    chart(rows, out, f"{scene_path}: {displacement_cm:g} cm of drive, first {transient_cm:g} cm "
          "dropped; errors against the reference, in units of the noise")
    return rows


def _tracer_radius(path: Path) -> float:
    from .writers import stored_scene

    return stored_scene(path).tracer_radius


def register(sub) -> None:
    """Add ``dragcell accuracy`` to ``dragcell``'s subparsers."""
    p = sub.add_parser("accuracy", help="DEM error against cost over numerical settings",
                       description=__doc__.splitlines()[0])
    p.add_argument("scene", type=Path, help="scene TOML (e.g. scenes/demo.toml)")
    p.add_argument("--out", type=Path, required=True, help="directory for runs, CSV and PNG")
    p.add_argument("--points", nargs="*", default=None, help=f"subset of {list(POINTS)}")
    p.add_argument("--displacement-cm", type=float, default=4.0)
    p.add_argument("--transient-cm", type=float, default=1.0)
    p.add_argument("--jobs", type=int, default=1, help="DEM runs in parallel")
    p.set_defaults(func=_command)


def _command(args: argparse.Namespace) -> int:
    rows = study(args.scene, args.out, labels=args.points, displacement_cm=args.displacement_cm,
                 transient_cm=args.transient_cm, jobs=args.jobs)
    for r in rows:
        errs = "  ".join(f"{k}={r[f'{k}_err_over_noise']:.2f}" for k in OBSERVABLES)
        print(f"{r['label']:>12}: {r['cost_s_per_cm']:.3g} s/cm (x{r['cost_ratio']:.2f})  "
              f"|err|/noise {errs}")
    fam = json.loads((args.out / "families.json").read_text())
    for name, obs in fam.items():
        print(f"family {name:>9}: " + "  ".join(f"{k}={m:.4g}+-{e:.2g}" for k, (m, e)
                                               in obs.items()))
    print(f"wrote {args.out / 'accuracy.csv'}, {args.out / 'accuracy.png'} and families.json")
    return 0
