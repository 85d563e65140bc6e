"""``dragcell accuracy`` and ``dragcell rate-study``: the studies of the DEM itself.

``dragcell accuracy SCENE.toml --out DIR`` runs seed ensembles at a fine reference and at
cheaper numerical settings (:mod:`experiments.studies.accuracy`); ``dragcell rate-study
SCENE.toml --out DIR`` runs seed families at rising drive rates and measures the quasi-static
range (:mod:`experiments.studies.rate`).  Each prints one line per setting or family and its
verdict.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from experiments.studies import accuracy, accuracy_design, rate, rate_study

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
    p.add_argument("--out", type=Path, required=True, help="directory for runs, CSV and PNG")
    p.add_argument(
        "--points",
        nargs="*",
        default=None,
        help=f"settings to run (default: {' '.join(accuracy_design.STUDY)}); any of "
        f"{list(accuracy_design.POINTS)}",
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
        default=1.0,
        help="start-up displacement left out of the analysis [cm] (default 1)",
    )
    p.add_argument("--jobs", type=int, default=1, help="DEM runs in parallel (default 1)")
    p.set_defaults(func=accuracy_command)


def accuracy_command(args: argparse.Namespace) -> int:
    """Run the accuracy study (handler of ``dragcell accuracy``)."""
    rows = accuracy.study(
        args.scene,
        args.out,
        labels=args.points,
        seeds=args.seeds,
        check_seeds=args.check_seeds,
        displacement_cm=args.displacement_cm,
        transient_cm=args.transient_cm,
        jobs=args.jobs,
    )
    for r in rows:
        errs = "  ".join(
            f"{k}={r[f'{k}_err_over_noise']:.2f}{'' if r[f'{k}_ok'] else '!'}"
            for k in accuracy_design.OBSERVABLES
        )
        print(
            f"{r['label']:>12}: {r['cost_s_per_cm']:.3g} s/cm (x{r['cost_ratio']:.2f})  "
            f"|bias|/noise {errs}"
        )
    best = accuracy_design.front_choice(rows)
    print(
        "cheapest setting within noise on every observable: "
        + (
            f"{best['label']} ({best['overrides'] or 'defaults'}, x{best['cost_ratio']:.2f})"
            if best
            else "none"
        )
    )
    print(f"wrote {args.out / 'accuracy.csv'}, accuracy.md, accuracy.png and families.json")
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
    p.add_argument("--jobs", type=int, default=1, help="DEM runs in parallel (default 1)")
    p.set_defaults(func=rate_command)


def rate_command(args: argparse.Namespace) -> int:
    """Run the rate study (handler of ``dragcell rate-study``)."""
    rows, ranged = rate_study.study(
        args.scene,
        args.out,
        rates=args.rates,
        gauge=args.gauge,
        reference_gauge=args.reference_gauge,
        fixed=args.fixed,
        seeds=args.seeds,
        displacement_cm=args.displacement_cm,
        transient_cm=args.transient_cm,
        sample_mm=args.sample_displacement_mm,
        jobs=args.jobs,
    )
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
