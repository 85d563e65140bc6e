"""``dragcell results``: the programme's results page from its sweep directories."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub) -> None:
    """Add ``dragcell results`` to ``dragcell``'s subparsers."""
    p = sub.add_parser(
        "results",
        help="the paper's programme: results page from its sweeps",
        description="Write docs/results-style results (results.md, figures, "
        "summaries, the sweep report) from the programme's sweep directories.",
    )
    p.add_argument(
        "runs",
        type=Path,
        help="directory holding the sweep directories friction/, packing_onset/, "
        "packing_onset_topup/, packing_mu/, tracer/, gauge_stiffness/, long_runs/ "
        "(missing ones are shown as not measured, with the command that measures them)",
    )
    p.add_argument("--out", type=Path, required=True, help="output directory (e.g. docs/results)")
    p.add_argument(
        "--rate",
        type=Path,
        default=None,
        metavar="DIR",
        help="the rate study's directory (dragcell rate-study --out DIR)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an earlier results directory (files you added there are kept)",
    )
    p.set_defaults(func=_command)


def _command(args: argparse.Namespace) -> int:
    from experiments.results.page import write_results

    path = write_results(args.runs, args.out, args.rate, force=args.force)
    print(f"wrote {path}")
    return 0
