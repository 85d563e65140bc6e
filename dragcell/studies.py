"""``dragcell accuracy`` and ``dragcell rate-study``: the studies of the DEM itself.

``dragcell accuracy SCENE.toml --out DIR`` runs seed ensembles at a fine reference and at
cheaper numerical settings (:mod:`experiments.studies.accuracy`); ``dragcell rate-study
SCENE.toml --out DIR`` runs seed families at rising drive rates and measures the quasi-static
range (:mod:`experiments.studies.rate`).  Each runs on the sweep engine into ``DIR``, an
ordinary sweep directory (``--jobs`` local workers or ``--scheduler``; a rerun skips the finished
points and only rebuilds the tables), then prints one line per setting or family and its verdict.
Exit status 1 when a point failed (listed, with its error in ``DIR/summary.csv``; the tables
leave out its setting and say so, and there are none when the reference setting failed),
143 on SIGTERM (the workers stopped, the running points pending again).
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from analysis.errors import InputError
from experiments.studies import accuracy, paper_cell, rate

#: The designs ``dragcell accuracy --design`` runs: the demo cell's settings, and the paper
#: cell's settings and ingredient table (:mod:`experiments.studies.paper_cell`).
DESIGNS = {
    "demo": accuracy.DEMO,
    "paper": paper_cell.ACCURACY,
    "ingredients": paper_cell.INGREDIENTS,
}

#: What ``dragcell accuracy --help`` says first.
ACCURACY = (
    "Speed against accuracy of the DEM: seed ensembles at a fine reference and at cheaper settings."
)
#: What ``dragcell rate-study --help`` says first.
RATE = "The quasi-static limit measured: seed families at rising drive rates in one scene."


def register(sub) -> None:
    """Add ``dragcell accuracy`` and ``dragcell rate-study`` to ``dragcell``'s subparsers."""
    _register_accuracy(sub)
    _register_rate(sub)


def _register_accuracy(sub) -> None:
    p = sub.add_parser(
        "accuracy", help="DEM error against cost over numerical settings", description=ACCURACY
    )
    p.add_argument("scene", type=Path, help="scene TOML (e.g. scenes/demo.toml)")
    p.add_argument("--out", type=Path, help="directory for runs, CSV and PNG (not with --list)")
    p.add_argument(
        "--design",
        choices=list(DESIGNS),
        default="demo",
        help="demo: the demo cell's settings (docs/accuracy.md); paper: the settings valid in "
        "the paper cell, observables in its units; ingredients: the paper cell's ingredient "
        "table (docs/ingredients.md); default demo",
    )
    p.add_argument(
        "--points",
        nargs="*",
        default=None,
        help="settings to run (default: every setting of the design's study; demo: "
        f"{' '.join(accuracy.STUDY)}, any of {list(accuracy.POINTS)})",
    )
    p.add_argument(
        "--list",
        action="store_true",
        help="print each point with its estimated cost (core-hours) and the total, and exit",
    )
    p.add_argument("--seeds", type=int, default=8, help="seeds per setting (>= 3, default 8)")
    p.add_argument(
        "--check-seeds",
        type=int,
        default=4,
        help="seeds of the reference's check (costly; <= --seeds; default 4)",
    )
    p.add_argument(
        "--displacement-cm", type=float, default=None, help="run length (default: the scene's own)"
    )
    p.add_argument(
        "--transient-cm",
        type=float,
        default=None,
        help="start-up displacement left out of the analysis [cm] (default: the design's, "
        "demo 1, paper and ingredients 3.5)",
    )
    _engine_options(p)
    p.set_defaults(func=accuracy_command)


def _engine_options(p) -> None:
    """``--jobs``, ``--scheduler`` and ``--no-progress``: how the study's sweep runs."""
    p.add_argument("--jobs", type=int, default=1, help="DEM runs in parallel (default 1)")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask cluster whose scheduler is at ADDRESS (as dragcell sweep)",
    )
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar on a terminal, and no line per finished point otherwise",
    )


def _engine(args: argparse.Namespace) -> dict:
    """Return the sweep engine's arguments of a study command."""
    if args.scheduler and args.jobs != 1:
        raise InputError(
            "--jobs counts local processes; with --scheduler the cluster's workers run the "
            "points (start them with 'dask worker ADDRESS')"
        )
    progress = False if args.no_progress else "bar" if sys.stderr.isatty() else "lines"
    return {"jobs": args.jobs, "scheduler": args.scheduler, "progress": progress}


def _run(study, args: argparse.Namespace, **kw):
    """Run a study on the sweep engine; ``None`` and a status when it has no tables."""
    from experiments.sweeps.execution import Terminated

    try:
        result, tables = study(args.scene, args.out, **kw, **_engine(args))
    except Terminated:
        print(
            f"dragcell: terminated; the workers are stopped and the points that were running "
            f"are pending in {args.out / 'summary.csv'} (rerun to resume)",
            file=sys.stderr,
        )
        return None, 128 + signal.SIGTERM
    print(
        f"{result.total} points, {result.ok} ok ({result.skipped} done before), "
        f"{result.failed} failed, {result.wall_time:.1f} s; summary {result.out / 'summary.csv'}"
    )
    for pid in result.failed_points:
        print(f"  failed: {pid} (error in {result.out / 'summary.csv'})")
    if tables is None:
        print("no tables: a point they need failed (rerun to retry the failed points)")
        return None, 1
    if result.failed:
        print("the tables leave out the settings whose runs failed (listed in their .md)")
        return tables, 1
    return tables, 0


def accuracy_command(args: argparse.Namespace) -> int:
    """Run the accuracy study (handler of ``dragcell accuracy``)."""
    design = DESIGNS[args.design]
    if args.list:
        return _list(args, design)
    if args.out is None:
        raise InputError("--out DIR is required (the directory the study writes)")
    rows, status = _run(
        accuracy.study,
        args,
        labels=args.points,
        seeds=args.seeds,
        check_seeds=args.check_seeds,
        displacement_cm=args.displacement_cm,
        transient_cm=args.transient_cm,
        design=design,
    )
    if rows is None:
        return status
    for r in rows:
        errs = "  ".join(
            f"{k}={r[f'{k}_err_over_noise']:.2f}{'' if r[f'{k}_ok'] else '!'}"
            for k in design.observables
        )
        print(
            f"{r['label']:>12}: {r['cost_s_per_cm']:.3g} s/cm (x{r['cost_ratio']:.2f})  "
            f"|bias|/noise {errs}"
        )
    if design.check is None:  # an ingredient table: which changes leave the answer alone
        same = [r["label"] for r in rows if r["within_noise"] and r["label"] != design.reference]
        print(
            "within noise on every observable (the answer does not need them): "
            + (", ".join(same) or "none")
        )
    else:
        best = accuracy.front_choice(rows, design.fine)
        print(
            "cheapest setting within noise on every observable: "
            + (
                f"{best['label']} ({best['overrides'] or 'defaults'}, x{best['cost_ratio']:.2f})"
                if best
                else "none"
            )
        )
    name = design.name
    print(f"wrote {args.out / (name + '.csv')}, {name}.md, {name}.png and families.json")
    return status


def _list(args: argparse.Namespace, design) -> int:
    """Print every point of the study with its estimated cost, the total per setting and all."""
    from experiments.studies.paired import sweep_cost

    plan = accuracy.sweep(
        args.scene,
        labels=args.points,
        seeds=args.seeds,
        check_seeds=args.check_seeds,
        displacement_cm=args.displacement_cm,
        design=design,
    )
    costs = sweep_cost(plan)
    by: dict[str, list] = {}
    for p in plan.points:
        c = costs[p.id]
        by.setdefault(p.params["setting"], []).append(c)
        print(f"{p.id}\t{c.steps} steps, {c.disks} disks\t~{c.core_hours:.3g} core-h (estimate)")
    for label, cs in by.items():
        print(f"setting {label}: {len(cs)} seeds, ~{sum(c.core_hours for c in cs):.3g} core-h")
    total = sum(c.core_hours for c in costs.values())
    print(
        f"total\t{len(plan.points)} points, ~{total:.3g} core-hours (estimate: "
        "dem_cell/cost.py, exact steps at the modelled throughput of the disk count and the "
        "solver iterations; preparation, sampling and I/O not counted)"
    )
    return 0


def _register_rate(sub) -> None:
    p = sub.add_parser(
        "rate-study",
        help="DEM statistics against the drive rate (quasi-static limit)",
        description=RATE,
    )
    p.add_argument("scene", type=Path, help="scene TOML (e.g. scenes/paper.toml)")
    p.add_argument("--out", type=Path, required=True, help="directory for runs, CSV and PNG")
    p.add_argument(
        "--rates",
        type=float,
        nargs="+",
        default=list(rate.RATES),
        help=f"plate frequencies [Hz] (default {' '.join(map(str, rate.RATES))})",
    )
    p.add_argument(
        "--gauge",
        nargs="*",
        default=list(rate.GAUGE),
        metavar="SECTION.KEY=VALUE",
        help=f"gauge overrides of the study (default {' '.join(rate.GAUGE)})",
    )
    p.add_argument(
        "--reference-gauge",
        nargs="*",
        default=list(rate.REFERENCE_GAUGE),
        metavar="SECTION.KEY=VALUE",
        help=f"gauge of the lowest rate's check (default {' '.join(rate.REFERENCE_GAUGE)})",
    )
    p.add_argument(
        "--check-rate",
        type=float,
        default=None,
        metavar="HZ",
        help="rate of the gauge check, one of --rates (default the lowest; give the finished "
        "study's when adding a slower rate to it)",
    )
    p.add_argument(
        "--set",
        nargs="*",
        default=[],
        metavar="SECTION.KEY=VALUE",
        dest="fixed",
        help="scene overrides of every run (default none)",
    )
    p.add_argument("--seeds", type=int, default=6, help="seeds per rate (>= 3, default 6)")
    p.add_argument(
        "--displacement-cm",
        type=float,
        default=rate.DISPLACEMENT_CM,
        help=f"plate displacement per run (default {rate.DISPLACEMENT_CM:g})",
    )
    p.add_argument(
        "--transient-cm",
        type=float,
        default=rate.TRANSIENT_CM,
        help=f"start-up left out of the analysis (default {rate.TRANSIENT_CM:g})",
    )
    p.add_argument(
        "--sample-displacement-mm",
        type=float,
        default=rate.SAMPLE_MM,
        help=f"plate displacement between samples (default {rate.SAMPLE_MM:g})",
    )
    _engine_options(p)
    p.set_defaults(func=rate_command)


def rate_command(args: argparse.Namespace) -> int:
    """Run the rate study (handler of ``dragcell rate-study``)."""
    tables, status = _run(
        rate.study,
        args,
        rates=args.rates,
        gauge=args.gauge,
        reference_gauge=args.reference_gauge,
        fixed=args.fixed,
        seeds=args.seeds,
        displacement_cm=args.displacement_cm,
        transient_cm=args.transient_cm,
        sample_mm=args.sample_displacement_mm,
        check=args.check_rate,
    )
    if tables is None:
        return status
    rows, ranged = tables
    for r in sorted(rows, key=lambda r: r["frequency_hz"]):
        bad = [k for k in rate.OBSERVABLES if not r[f"{k}_ok"]]
        print(
            f"{r['label']:>20}: {r['cost_s_per_cm']:.3g} CPU s/cm ({r['speedup']:.1f}x), "
            f"I_b = {r['substrate_number']:.2g}, "
            + ("within noise" if not bad else "outside noise on " + ", ".join(bad))
        )
    best = rate.fastest_within(rows)
    print(
        "fastest rate within noise family by family (with every slower one): "
        + (f"{best['label']} ({best['speedup']:.1f}x cheaper per cm)" if best else "none")
    )
    top = rate.range_end(ranged)
    print(
        "quasi-static range (every pooled trend within noise up to f*): "
        + (f"up to {1e3 * top:g} mHz" if top else "not even the second rate")
    )
    print(f"wrote {args.out / 'rate.csv'}, rate.md and rate.png")
    return 0
