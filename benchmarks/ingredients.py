"""Model no more than a scene needs: remove or change one physical ingredient at a time.

Each variant is the demo cell on seeds 1..``--seeds`` (the same prepared packings as
``dragcell accuracy``) over the same plate displacement (the scene's run length, first 1 cm
dropped), compared seed by seed with that study's ``default/seed*.h5`` runs (``--base DIR``,
reused, not re-run) by :func:`experiments.studies.accuracy_design.table`: the paired bias in units
of the noise of one run (the default seeds' spread), and the verdict "within noise" -- an
ingredient whose removal stays within noise on every observable does not change the answer.
Cost is CPU seconds per cm of plate displacement.  Variants:

- ``no_spin_friction``: the plate's torque on each disk (the ``SimpleMotor``) removed;
- ``no_wall_friction``: ``friction.disk_wall = 0``;
- ``restitution_0.5``: ``friction.restitution = 0.5`` (default 0);
- ``gauge_zeta_0`` / ``gauge_zeta_2``: ``gauge.damping_ratio`` 0 / 2 (default 0.5);
- ``sample_5ms``: ``output.sample_interval_s = 0.005`` (default 0.02); the series is also
  reduced to 20 ms by point sampling and by 20 ms block averaging, to show what averaging the
  gauge signal changes.

Writes ``OUT/ingredients.csv`` and ``OUT/ingredients.md``.  Usage:
``python benchmarks/ingredients.py --base out/accuracy --out out/ingredients --jobs 2``
(~25 CPU min for 4 seeds).
"""

from __future__ import annotations

import argparse
import csv
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pymunk

from dem_cell import drive
from dem_cell.scene import load_scene
from experiments.studies import accuracy, accuracy_design, accuracy_tables

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "demo.toml"
SMALL_DIAMETER = load_scene(SCENE).disks.diameters[0]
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


def run(label: str, out: Path, displacement_cm: float | None, seed: int) -> Path:
    """Run one variant on one seed (cached, as ``dragcell accuracy`` runs its settings)."""
    original = drive.add_plate_friction
    if label == "no_spin_friction":
        drive.add_plate_friction = _without_spin(original)
    try:
        return accuracy.run_point(SCENE, label, VARIANTS[label], seed, out, displacement_cm)
    finally:
        drive.add_plate_friction = original


def reduced(p: dict, factor: int, mode: str) -> dict:
    """The 5 ms series reduced to ``factor`` x coarser sampling by points or block means."""
    f = p["force"][: p["force"].size // factor * factor]
    f = f[::factor] if mode == "points" else f.reshape(-1, factor).mean(axis=1)
    obs = accuracy_design.observables(f, p["dt"] * factor, p["speed"])
    obs["mean_overlap"] = p["obs"]["mean_overlap"]
    return {**p, "force": f, "dt": p["dt"] * factor, "obs": obs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, default=Path("out/accuracy"))
    ap.add_argument("--out", type=Path, default=Path("out/ingredients"))
    ap.add_argument("--seeds", type=int, default=4, help="seeds per variant (1..N)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument(
        "--displacement-cm",
        type=float,
        default=None,
        help="run length (default: the scene's, as dragcell accuracy)",
    )
    ap.add_argument("--transient-cm", type=float, default=1.0)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    tr = args.transient_cm / 100
    default = accuracy.read_family(args.base / "default", tr)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {
            (lab, s): pool.submit(run, lab, args.out, args.displacement_cm, s)
            for lab in VARIANTS
            for s in range(1, args.seeds + 1)
        }
        paths = {key: f.result() for key, f in futures.items()}
    # the default family is both the reference (paired bias) and the noise of one run
    runs = {"reference": default, "default": default}
    for (lab, s), path in paths.items():
        runs.setdefault(lab, {})[s] = accuracy.read_point(path, tr)
    for mode in ("points", "means"):
        runs[f"sample_5ms->20ms_{mode}"] = {
            s: reduced(p, 4, mode) for s, p in runs["sample_5ms"].items()
        }
    rows = [r for r in accuracy_design.table(runs, SMALL_DIAMETER) if r["label"] != "reference"]
    for r in rows:
        print(
            f"{r['label']:>24}: x{r['cost_ratio']:.2f}  "
            + "  ".join(
                f"{k}={r[f'{k}_err_over_noise']:.2f}+-{r[f'{k}_se_over_noise']:.2f}"
                f"{'' if r[f'{k}_ok'] else '!'}"
                for k in accuracy_design.OBSERVABLES
            ),
            flush=True,
        )
    with open(args.out / "ingredients.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (args.out / "ingredients.md").write_text(accuracy_tables.markdown(rows))
    print(f"wrote {args.out / 'ingredients.csv'} and ingredients.md")


if __name__ == "__main__":
    main()
