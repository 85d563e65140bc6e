"""``dragcell sweep`` and ``dragcell report``: virtual experiments and their paper-style report.

``dragcell sweep SWEEP.toml --out DIR [--workers N | --scheduler ADDRESS]`` runs every point of
a sweep (``docs/sweeps.md``) with one progress bar (one line per finished point when stderr is
not a terminal), keeping ``DIR/summary.csv`` current; a rerun skips finished points, and a
second sweep into a directory that a running one holds is refused.  It exits 0 when every point
is ok and 1 when some failed (they are listed in the summary with their errors), 143 on
SIGTERM (the workers stopped, the running points pending again).  ``dragcell report DIR
[DIR ...] --out REPORT_DIR`` writes the figures and ``index.html``.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from analysis.errors import InputError


def register(subparsers) -> None:
    """Add the ``sweep`` and ``report`` subcommands to ``dragcell``'s subparsers."""
    sweep = subparsers.add_parser(
        "sweep",
        help="run a sweep of DEM scenes (local processes or a Dask cluster)",
        description="Run every point of a sweep declared in TOML (a base scene plus axes and "
        "replicas); resumable, failure-tolerant, with a summary table kept up to date.",
    )
    sweep.add_argument("sweep", type=Path, help="sweep TOML file (see scenes/sweeps/)")
    sweep.add_argument("--out", type=Path, help="output directory (rerun it to resume)")
    sweep.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help=f"local worker processes (default: the CPUs available, {_cpus()} here)",
    )
    sweep.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask cluster whose scheduler is at ADDRESS (e.g. tcp://10.0.0.1:8786)",
    )
    sweep.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a key of the base scene for every point (repeatable; after the file's "
        "[set]), e.g. retarget a protocol to another cell",
    )
    sweep.add_argument(
        "--keep-failed",
        action="store_true",
        help="do not rerun points an earlier run recorded as failed",
    )
    sweep.add_argument(
        "--list",
        action="store_true",
        help="print the points (id, parameters and, for DEM points, the estimated "
        "cost in core-hours) and the total, and exit",
    )
    sweep.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar on a terminal, and no line per finished point otherwise",
    )
    sweep.set_defaults(func=sweep_command)
    report = subparsers.add_parser(
        "report",
        help="figures and an HTML page comparing sweep results with the paper",
        description="Write PNG figures (the DEM counterparts of the paper's figures) and an "
        "index.html with the paper-vs-DEM table from one or more sweep directories.",
    )
    report.add_argument(
        "dirs",
        type=Path,
        nargs="+",
        metavar="DIR",
        help="sweep output directories (results are merged)",
    )
    report.add_argument("--out", type=Path, required=True, help="report directory to write")
    report.add_argument(
        "--force",
        action="store_true",
        help="replace an earlier report in --out (files you added there are kept)",
    )
    report.set_defaults(func=report_command)


#: Most local workers per available CPU (a point is single-threaded and CPU-bound).
WORKERS_PER_CPU = 4


def sweep_command(args: argparse.Namespace) -> int:
    """Run a sweep (handler of ``dragcell sweep``)."""
    from experiments.sweeps.execution import Terminated, run_sweep
    from experiments.sweeps.file import load_sweep

    sweep = load_sweep(args.sweep, args.overrides)
    if args.list:
        return _list(sweep)
    if args.out is None:
        raise InputError("--out DIR is required (the directory the sweep writes)")
    if args.scheduler and args.workers is not None:
        raise InputError(
            "--workers counts local processes; with --scheduler the cluster's "
            "workers run the points (start them with 'dask worker ADDRESS')"
        )
    workers = _cpus() if args.workers is None else args.workers
    most = WORKERS_PER_CPU * _cpus()
    if not 1 <= workers <= most:
        raise InputError(
            f"--workers {workers} must be in 1..{most} ({WORKERS_PER_CPU} x the {_cpus()} CPUs "
            "this process may use: each worker is a process, and more only compete for them)"
        )
    try:
        result = run_sweep(
            sweep,
            args.out,
            workers=workers,
            scheduler=args.scheduler,
            progress=_progress_mode(args.no_progress, sys.stderr.isatty()),
            retry_failed=not args.keep_failed,
        )
    except Terminated:
        print(
            f"dragcell: terminated; the workers are stopped and the points that were running "
            f"are pending in {args.out / 'summary.csv'} (rerun to resume)",
            file=sys.stderr,
        )
        return 128 + signal.SIGTERM
    print(
        f"sweep {sweep.name}: {result.total} points, {result.ok} ok "
        f"({result.skipped} done before), {result.failed} failed, "
        f"{result.wall_time:.1f} s; summary {result.out / 'summary.csv'}"
    )
    for pid in result.failed_points:
        print(f"  failed: {pid} (error in {result.out / 'summary.csv'})")
    return 1 if result.failed else 0


def _progress_mode(disabled: bool, terminal: bool) -> bool | str:
    """Return a bar on a terminal; in a log one line per finished point, not carriage returns."""
    if disabled:
        return False
    return "bar" if terminal else "lines"


def _list(sweep) -> int:
    """Print each point with its estimated cost (DEM points), then the total."""
    from dem_cell.cost import THROUGHPUT_ANCHORS, run_cost
    from experiments.sweeps.points import POINTS

    dem = sweep.point == POINTS["dem"]
    total = 0.0
    for p in sweep.points:
        params = ", ".join(f"{k} = {v}" for k, v in p.params.items())
        line = f"{p.id}\tseed {p.seed}\t{params}"
        if dem:
            cost = run_cost(p.scene)
            total += cost.core_hours
            line += (
                f"\t{cost.steps} steps, {cost.disks} disks, "
                f"~{cost.core_hours:.2g} core-h (estimate)"
            )
        print(line)
    if dem:
        (n1, r1), (n2, r2) = THROUGHPUT_ANCHORS
        print(
            f"total\t{len(sweep.points)} points, ~{total:.3g} core-hours (estimate: exact "
            f"steps at a modelled {r1:g} steps/s for {n1} disks .. {r2:g} for {n2} on one core, "
            "dem_cell/cost.py; preparation and I/O not counted)"
        )
    else:
        print(
            f"total\t{len(sweep.points)} points (cost not estimated for point function "
            f"{sweep.point})"
        )
    return 0


def report_command(args: argparse.Namespace) -> int:
    """Write the report (handler of ``dragcell report``)."""
    from experiments.report.page import write_report

    index = write_report(args.dirs, args.out, force=args.force)
    print(f"wrote {index}")
    return 0


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1
