"""Running the rate study: every family on every seed, then its tables and charts in ``DIR``.

:func:`study` is ``dragcell rate-study``: it runs (or reuses) the runs of every family
(:func:`run_all`, one DEM run per family and seed, :func:`experiments.studies.accuracy.run_point`)
and writes ``DIR/rate.md``, ``rate.csv``, ``range.csv``, ``trends.csv``, ``rate_coarse.csv``,
``rate_vs_reference_gauge.csv``, ``rate.png`` and ``rate_collapse.png`` from the computation of
:mod:`experiments.studies.rate`.
"""

from __future__ import annotations

import csv
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from analysis.errors import InputError

from . import accuracy, accuracy_tables
from .rate import (
    CHECK,
    DISPLACEMENT_CM,
    GAUGE,
    RATES,
    REFERENCE_GAUGE,
    SAMPLE_MM,
    TRANSIENT_CM,
    UNITS,
    coarsen,
    families,
    label,
    quasi_static_range,
    rate_table,
    read_runs,
    trends,
)
from .rate_charts import chart, collapse
from .rate_tables import markdown, range_markdown, trend_markdown


def run_all(
    scene_path,
    out: Path,
    fams: dict[str, list[str]],
    seeds: int,
    *,
    displacement_cm: float = DISPLACEMENT_CM,
    sample_mm: float = SAMPLE_MM,
    jobs: int = 1,
) -> dict[tuple[str, int], Path]:
    """Run (or reuse) every family on seeds 1..``seeds``; return {(label, seed): path}.

    Every family's scene is loaded (validated) before anything runs.  The study's own families
    go first, slowest first (the pool's last tasks are then short ones), and the gauge check
    last: an interrupted study has its rates complete first.
    """
    from dem_cell.scene import load_scene

    common = [f"output.sample_displacement_mm={sample_mm:.12g}"]
    tasks = []
    for lab, over in fams.items():
        scene = load_scene(scene_path, [*over, *common, f"run.displacement_cm={displacement_cm}"])
        snap = scene.steps(0.01 / scene.speed) * scene.solver.dt  # a snapshot per cm of drive
        steps = scene.duration / scene.solver.dt
        tasks += [(steps, lab, [*over, *common], s, snap) for s in range(1, seeds + 1)]
    tasks.sort(key=lambda t: (t[1].endswith(CHECK), -t[0]))
    out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {
            (lab, s): pool.submit(
                accuracy.run_point, scene_path, lab, over, s, out, displacement_cm, snap
            )
            for _, lab, over, s, snap in tasks
        }
        return {k: f.result() for k, f in futures.items()}


def study(
    scene_path,
    out: Path,
    *,
    rates=RATES,
    gauge=GAUGE,
    reference_gauge=REFERENCE_GAUGE,
    fixed=(),
    seeds: int = 6,
    displacement_cm: float = DISPLACEMENT_CM,
    transient_cm: float = TRANSIENT_CM,
    sample_mm: float = SAMPLE_MM,
    jobs: int = 1,
) -> list[dict]:
    """Run (or reuse) every family, write the tables and charts.

    Returns the family rows (:func:`rate_table`) and the range (:func:`quasi_static_range`).
    """
    from dem_cell.scene import load_scene
    from dem_cell.timescales import mean_diameter

    if len(rates) < 2 or min(rates) <= 0:
        raise InputError(f"--rates {' '.join(map(str, rates))}: give two or more rates > 0 Hz")
    if not 3 <= seeds <= 1000:
        raise InputError(f"--seeds {seeds}: must be in [3, 1000] (the noise needs 3 seeds)")
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: must be >= 1")
    if not 0 <= transient_cm < displacement_cm:
        raise InputError(
            f"--transient-cm {transient_cm:g}: must be in [0, --displacement-cm = "
            f"{displacement_cm:g})"
        )
    fams = families(rates, gauge, reference_gauge, fixed)
    paths = run_all(
        scene_path,
        out,
        fams,
        seeds,
        displacement_cm=displacement_cm,
        sample_mm=sample_mm,
        jobs=jobs,
    )
    runs = read_runs(paths, mean_diameter(load_scene(scene_path)), transient_cm)
    rows = rate_table(runs, fams, scene_path)
    accuracy_tables.write_csv(rows, out / "rate.csv")
    study_rates = {r["label"]: r["frequency_hz"] for r in rows if not r["label"].endswith(CHECK)}
    fitted = trends(runs, study_rates, label(min(rates)))
    ranged = quasi_static_range(runs, study_rates, label(min(rates)))
    accuracy_tables.write_csv(ranged, out / "range.csv")
    with open(out / "trends.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["observable", "unit", "slope_per_hz", "slope_se", "noise", "limit_hz"])
        for k, t in fitted.items():
            w.writerow([k, UNITS[k], t["slope"], t["slope_se"], t["noise"], t["limit_hz"]])
    today = rate_table(runs, fams, scene_path, reference=label(min(rates)) + CHECK)
    accuracy_tables.write_csv(today, out / "rate_vs_reference_gauge.csv")
    coarse = coarsen(runs, mean_diameter(load_scene(scene_path)), 4)
    coarse_rows = rate_table(coarse, fams, scene_path)
    accuracy_tables.write_csv(coarse_rows, out / "rate_coarse.csv")
    coarse_range = quasi_static_range(coarse, study_rates, label(min(rates)))
    (out / "rate.md").write_text(
        markdown(rows)
        + "\n"
        + range_markdown(ranged)
        + "\n"
        + trend_markdown(fitted)
        + f"\nThe same runs read every 4th sample ({4 * sample_mm:g} mm):"
        "\n\n"
        + markdown(coarse_rows)
        + "\n"
        + range_markdown(coarse_range)
        + "\nAgainst the lowest rate with the reference gauge (the "
        "settings before the study):\n\n" + markdown(today)
    )
    what = (
        f"{scene_path}: {seeds} seeds x {displacement_cm:g} cm, first {transient_cm:g} cm "
        f"dropped, sampled every {sample_mm:g} mm"
    )
    chart(rows, out / "rate.png", f"{what}; paired bias against {label(min(rates))}", fitted)
    collapse(runs, mean_diameter(load_scene(scene_path)), out / "rate_collapse.png", what)
    return rows, ranged
