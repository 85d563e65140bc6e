"""Model no more than a scene needs: remove or change one physical ingredient at a time.

Each variant is the demo cell on seeds 1..``--seeds`` (the same prepared packings as
``dragcell accuracy``) over the same plate displacement (the scene's run length, first 1 cm
dropped), compared seed by seed with that study's ``default`` runs (``--base DIR``, its sweep
directory, reused, not re-run) by :func:`experiments.studies.accuracy.table`: the paired bias in
units of the noise of one run (the default seeds' spread), and the verdict "within noise" -- an
ingredient whose removal stays within noise on every observable does not change the answer.
Cost is CPU seconds per cm of plate displacement.  Variants:

- ``no_spin_friction``: the plate's torque on each disk (the ``SimpleMotor``) removed;
- ``no_wall_friction``: ``friction.disk_wall = 0``;
- ``restitution_0.5``: ``friction.restitution = 0.5`` (default 0);
- ``gauge_zeta_0`` / ``gauge_zeta_2``: ``gauge.damping_ratio`` 0 / 2 (default 0.5);
- ``sample_5ms``: ``output.sample_interval_s = 0.005`` (default 0.02); the series is also
  reduced to 20 ms by point sampling and by 20 ms block averaging, to show what averaging the
  gauge signal changes.

The variants run as studies on the sweep engine (:mod:`experiments.studies.paired`) into
the sweep directories ``OUT/runs`` and ``OUT/no_spin`` (the latter with the point function
``ingredients:no_spin_point``, importable because the script's folder is on the path);
finished points are reused.  Writes ``OUT/ingredients.csv`` and ``OUT/ingredients.md``.  Usage:
``python benchmarks/ingredients.py --base out/accuracy --out out/ingredients --jobs 2``
(~25 CPU min for 4 seeds).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import pymunk

from dem_cell import drive
from dem_cell.scene import load_scene
from experiments.studies import accuracy, paired
from experiments.sweeps.execution import run_sweep
from experiments.sweeps.points import dem_point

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


def no_spin_point(scene, out: Path) -> None:
    """Point function of ``no_spin_friction``: the DEM without the plate's torque on a disk."""
    original = drive.add_plate_friction
    drive.add_plate_friction = _without_spin(original)
    try:
        dem_point(scene, out)
    finally:
        drive.add_plate_friction = original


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
    default = paired.read_families(args.base, tr, accuracy.observe).runs["default"]
    common = [f"output.snapshot_interval_s={accuracy.SNAPSHOT_S:.12g}"]
    if args.displacement_cm:
        common.append(f"run.displacement_cm={args.displacement_cm}")
    seeds = range(1, args.seeds + 1)
    plain = {k: v for k, v in VARIANTS.items() if k != "no_spin_friction"}
    for name, table, point in (
        ("runs", plain, "dem"),
        ("no_spin", {"no_spin_friction": []}, "ingredients:no_spin_point"),
    ):
        study = paired.study_sweep(
            f"ingredients-{name}", SCENE, paired.settings(table, seeds, common), point=point
        )
        run_sweep(study, args.out / name, workers=args.jobs, progress="lines")
    # the default family is both the reference (paired bias) and the noise of one run
    found = {}
    for name in ("runs", "no_spin"):
        found |= paired.read_families(args.out / name, tr, accuracy.observe).runs
    runs = {"reference": default, "default": default, **{k: found[k] for k in VARIANTS}}
    for mode in ("points", "means"):
        runs[f"sample_5ms->20ms_{mode}"] = {
            s: reduced(p, 4, mode) for s, p in runs["sample_5ms"].items()
        }
    rows = [r for r in accuracy.table(runs, SMALL_DIAMETER) if r["label"] != "reference"]
    for r in rows:
        print(
            f"{r['label']:>24}: x{r['cost_ratio']:.2f}  "
            + "  ".join(
                f"{k}={r[f'{k}_err_over_noise']:.2f}+-{r[f'{k}_se_over_noise']:.2f}"
                f"{'' if r[f'{k}_ok'] else '!'}"
                for k in accuracy.OBSERVABLES
            ),
            flush=True,
        )
    with open(args.out / "ingredients.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (args.out / "ingredients.md").write_text(accuracy.markdown(rows))
    print(f"wrote {args.out / 'ingredients.csv'} and ingredients.md")


if __name__ == "__main__":
    main()
