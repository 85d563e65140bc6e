"""Model no more than a scene needs: remove or change one physical ingredient at a time.

Each variant is the demo cell (seed 1, same prepared packing) over the same plate displacement
as ``dragcell accuracy`` (the scene's run length, first 1 cm dropped), compared with that
study's ``default/seed1.h5`` run (``--base DIR``, reused, not re-run); differences are in units
of the noise of a difference of two runs (:func:`dem_cell.accuracy.difference_noise` of the
study's default seeds).  Cost is CPU seconds per cm of plate displacement.  Variants:

- ``no_spin_friction``: the plate's torque on each disk (the ``SimpleMotor``) removed;
- ``no_wall_friction``: ``friction.disk_wall = 0``;
- ``restitution_0.5``: ``friction.restitution = 0.5`` (default 0);
- ``gauge_zeta_0`` / ``gauge_zeta_2``: ``gauge.damping_ratio`` 0 / 2 (default 0.5);
- ``sample_5ms``: ``output.sample_interval_s = 0.005`` (default 0.02); the series is also
  reduced to 20 ms by point sampling and by 20 ms block averaging, to show what averaging the
  gauge signal changes.

Writes ``OUT/ingredients.csv``.  Usage:
``python benchmarks/ingredients.py --base out/accuracy --out out/ingredients`` (~4 CPU min).
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import h5py
import numpy as np
import pymunk

from dem_cell import accuracy, drive
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "demo.toml"
VARIANTS = {
    "no_spin_friction": [],
    "no_wall_friction": ["friction.disk_wall=0"],
    "restitution_0.5": ["friction.restitution=0.5"],
    "gauge_zeta_0": ["gauge.damping_ratio=0"],
    "gauge_zeta_2": ["gauge.damping_ratio=2"],
    "sample_5ms": ["output.sample_interval_s=0.005"],
}


def _without_spin(original):
    def add(space, bodies, radii, scene):
        original(space, bodies, radii, scene)
        space.remove(*[c for c in space.constraints if isinstance(c, pymunk.SimpleMotor)])
    return add


def run(label: str, out: Path, displacement_cm: float | None) -> Path:
    """Run one variant (cached); returns its run file."""
    path = out / f"{label}.h5"
    if path.exists():
        return path
    length = [f"run.displacement_cm={displacement_cm}"] if displacement_cm else []
    scene = load_scene(SCENE, [*VARIANTS[label], *length, "run.seed=1",
                               "output.snapshot_interval_s=2.0"])
    original = drive.add_plate_friction
    if label == "no_spin_friction":
        drive.add_plate_friction = _without_spin(original)
    start = time.process_time()
    try:
        run_scene(scene, path)
    finally:
        drive.add_plate_friction = original
    with h5py.File(path, "a") as h5:
        h5.attrs["accuracy_cpu_s"] = time.process_time() - start
    return path


def compare(label: str, p: dict, base: dict, sigma: dict) -> dict:
    """One row: observable changes against the default run, in units of the noise."""
    row = {"variant": label, "cost_s_per_cm": p["cost_s_per_cm"],
           "cost_ratio": p["cost_s_per_cm"] / base["cost_s_per_cm"]}
    for k in accuracy.OBSERVABLES:
        if k == "ks":
            value = accuracy.ks(p["force"], base["force"])
            delta = value
        else:
            value, delta = p["obs"][k], p["obs"][k] - base["obs"][k]
        row.update({k: value, f"{k}_change": delta,
                    f"{k}_over_noise": abs(delta) / sigma[k] if sigma[k] > 0 else np.nan})
    return row


def reduced(p: dict, factor: int, mode: str) -> dict:
    """The 5 ms series reduced to ``factor`` x coarser sampling by points or block means."""
    f = p["force"][: p["force"].size // factor * factor]
    f = f[::factor] if mode == "points" else f.reshape(-1, factor).mean(axis=1)
    obs = accuracy.observables(f, p["dt"] * factor, p["speed"])
    obs["mean_overlap"] = p["obs"]["mean_overlap"]
    return {**p, "force": f, "dt": p["dt"] * factor, "obs": obs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, default=Path("out/accuracy"))
    ap.add_argument("--out", type=Path, default=Path("out/ingredients"))
    ap.add_argument("--displacement-cm", type=float, default=None,
                    help="run length (default: the scene's, as dragcell accuracy)")
    ap.add_argument("--transient-cm", type=float, default=1.0)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    tr = args.transient_cm / 100
    family = accuracy.read_family(args.base / "default", tr)
    base = family[1]
    sigma = accuracy.difference_noise(family)
    rows = [compare("default", base, base, sigma)]
    for label in VARIANTS:
        p = accuracy.read_point(run(label, args.out, args.displacement_cm), tr)
        rows.append(compare(label, p, base, sigma))
        if label == "sample_5ms":
            for mode in ("points", "means"):
                rows.append(compare(f"sample_5ms->20ms_{mode}", reduced(p, 4, mode), base,
                                    sigma))
        print({k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in rows[-1].items()},
              flush=True)
    with open(args.out / "ingredients.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {args.out / 'ingredients.csv'}")


if __name__ == "__main__":
    main()
