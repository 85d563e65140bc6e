"""Speed against accuracy of the DEM: seed ensembles at a fine reference and at cheaper settings.

``dragcell accuracy SCENE.toml --out DIR`` runs every numerical setting of :data:`POINTS` on the
same ``--seeds`` prepared packings (seeds 1..R, each a typical run: the scene's own length unless
``--displacement-cm`` says otherwise) and writes ``DIR/accuracy.csv`` (one row per setting; the
same as Markdown in ``DIR/accuracy.md``),
``DIR/accuracy.png`` (one panel per observable: bias in units of one run's noise against cost,
Pareto front marked) and ``DIR/families.json``.  Cost is CPU time of the run's process per cm of
plate displacement (pymunk steps on one thread), so a shared machine does not distort it.

Observables, the noise of one run and the verdicts are in :mod:`~.accuracy_design`, the CSV and
Markdown table in :mod:`~.accuracy_tables`, the chart in :mod:`~.accuracy_charts`.

The reference is checked the same way: ``check`` halves its time step once more and must be
within noise of it; at twice the reference's cost it gets ``--check-seeds`` seeds (its bias
is paired on the seeds it shares with the reference).
"""

from __future__ import annotations

import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import h5py
import numpy as np

from analysis.errors import InputError
from analysis.readers import read_series

from .accuracy_charts import chart
from .accuracy_design import CHECK, FINE, OBSERVABLES, POINTS, REFERENCE, STUDY, observables, table
from .accuracy_tables import markdown, write_csv


def run_point(
    scene_path,
    label: str,
    overrides: list[str],
    seed: int,
    out_dir: Path,
    displacement_cm: float | None,
    snapshot_interval_s: float = 2.0,
) -> Path:
    """Run one setting on one seed (cached: an existing complete file is reused)."""
    from dem_cell.runner import run_scene
    from dem_cell.scene import load_scene

    path = out_dir / label / f"seed{seed}.h5"
    extra = [f"run.seed={seed}", f"output.snapshot_interval_s={snapshot_interval_s:.12g}"]
    if displacement_cm:
        extra.append(f"run.displacement_cm={displacement_cm}")
    scene = load_scene(scene_path, [*overrides, *extra])
    if path.exists():
        _check_cached(path, scene)
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    start = time.process_time()  # CPU seconds: robust to a shared machine (pymunk is serial)
    part = run_scene(scene, path.with_suffix(".tmp.h5"))
    with h5py.File(part, "a") as h5:
        h5.attrs["accuracy_cpu_s"] = time.process_time() - start
    part.rename(path)  # complete with its cost, or not there at all
    return path


def _check_cached(path: Path, scene) -> None:
    """Refuse a cached run made from another scene (e.g. before the defaults changed)."""
    from dem_cell.scene import first_difference

    with h5py.File(path, "r") as h5:
        stored = json.loads(h5.attrs["parameters"])["scene"]
    diff = first_difference(stored, json.loads(json.dumps(scene.table)))
    if diff is not None:
        section, key, old, value = diff
        raise InputError(
            f"{path}: cached run has {section}.{key} = {old!r}, this study "
            f"asks for {value!r}; delete it or choose another --out"
        )


def read_point(path: Path, transient_m: float, observe=observables) -> dict:
    """Force after the transient, observables, mean contact overlap and cost of one run file.

    ``observe(force [N], dt [s], speed [m/s]) -> dict`` computes the observables
    (default :func:`observables`).
    """
    s = read_series(path)
    x = s.extra["plate_angle"] * _tracer_radius(path)
    force = s.force[x > transient_m]
    obs = observe(force, s.dt, s.speed)
    with h5py.File(path, "r") as h5:
        meta = json.loads(h5.attrs["run_metadata"])
        snaps = h5["snapshots"]
        overlaps = [
            snaps[k]["contact_overlap"][()]
            for k in snaps
            if snaps[k].attrs["time"] * s.speed > transient_m
        ]
        cpu = float(h5.attrs.get("accuracy_cpu_s", meta["wall_time_s"]))
    ov = np.concatenate(overlaps) if overlaps else np.zeros(0)
    obs["mean_overlap"] = float(ov.mean()) if ov.size else math.nan
    displacement_cm = 100 * float(x[-1])
    return {
        "force": force,
        "obs": obs,
        "cpu_s": cpu,
        "steps": meta["steps"],
        "cost_s_per_cm": cpu / displacement_cm,
        "dt": s.dt,
        "speed": s.speed,
    }


def read_family(directory: Path, transient_m: float) -> dict[int, dict]:
    """Every ``seed<N>.h5`` of one setting's directory of a study, by seed."""
    paths = {int(p.stem[4:]): p for p in Path(directory).glob("seed*.h5") if p.stem[4:].isdigit()}
    if not paths:
        raise InputError(f"{directory}: no seed*.h5 runs; run dragcell accuracy first")
    return {s: read_point(paths[s], transient_m) for s in sorted(paths)}


def study(
    scene_path,
    out: Path,
    *,
    labels: list[str] | None = None,
    seeds: int = 8,
    check_seeds: int = 4,
    displacement_cm: float | None = None,
    transient_cm: float = 1.0,
    jobs: int = 1,
) -> list[dict]:
    """Run (or reuse) every point on every seed, write the CSV, chart and families; return rows."""
    from dem_cell.scene import load_scene

    labels = labels or list(STUDY)
    unknown = [lab for lab in labels if lab not in POINTS]
    if unknown or REFERENCE not in labels:
        raise InputError(
            f"--points {' '.join(labels)}: unknown {unknown} or no 'reference'; "
            f"choose from {list(POINTS)}"
        )
    if not 3 <= seeds <= 1000:
        raise InputError(f"--seeds {seeds}: must be in [3, 1000] (the noise needs 3 seeds)")
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: must be >= 1")
    if not 0 <= transient_cm < 1e4:
        raise InputError(f"--transient-cm {transient_cm:g}: must be in [0, 1e4)")
    if not 3 <= check_seeds <= seeds:
        raise InputError(f"--check-seeds {check_seeds}: must be in [3, --seeds = {seeds}]")
    scene = load_scene(scene_path)
    out.mkdir(parents=True, exist_ok=True)
    # reference and check are the costliest settings and go first (the pool's last tasks are
    # then short ones); the check, twice the reference's cost, gets check_seeds seeds
    # (enough to see a bias on paired seeds)
    tasks = [
        (lab, s)
        for lab in sorted(labels, key=lambda lab: lab not in FINE)
        for s in range(1, (check_seeds if lab == CHECK else seeds) + 1)
    ]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {
            t: pool.submit(run_point, scene_path, t[0], POINTS[t[0]], t[1], out, displacement_cm)
            for t in tasks
        }
        paths = {t: f.result() for t, f in futures.items()}
    runs: dict[str, dict[int, dict]] = {lab: {} for lab in labels}
    for (lab, s), p in paths.items():
        runs[lab][s] = read_point(p, transient_cm / 100)
    rows = table(runs, scene.disks.diameters[0])
    write_csv(rows, out / "accuracy.csv")
    (out / "accuracy.md").write_text(markdown(rows))
    fams = {
        r["label"]: {k: (r[k], r[f"{k}_bias"], r[f"{k}_se"]) for k in OBSERVABLES} for r in rows
    }
    with open(out / "families.json", "w") as fh:
        json.dump(
            {"columns": ["family mean", "bias vs reference", "standard error"], "families": fams},
            fh,
            indent=1,
        )
    length = f"{displacement_cm:g} cm" if displacement_cm else "the scene's run length"
    chart(
        rows,
        out,
        f"{scene_path}: {seeds} seeds x {length}, first {transient_cm:g} cm "
        "dropped; bias against the reference on the same seeds",
    )
    return rows


def _tracer_radius(path: Path) -> float:
    from dem_cell.runfile import stored_scene

    return stored_scene(path).tracer.orbit_radius
