"""``dragcell demo``: a small virtual experiment end to end, in a minute or two.

The spring-failure model at four drive speeds goes through the shared analysis pipeline
(k_eff from the rate peaks across speeds), and -- when the DEM package provides its demo scene
-- a short DEM run of the drag cell goes through exactly the same pipeline.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

from analysis.pipeline import report, summarize
from analysis.readers import read_series
from analysis.runfile import refuse_existing
from spring_model.io import write_run
from spring_model.model import SpringModel, simulate
from spring_model.thresholds import Exponential

from .formatting import human_fits, human_summary

#: Drive speeds of the model demo [m/s], spanning the paper's upper decade.
DEMO_SPEEDS = (1.25e-4, 2.5e-4, 5e-4, 1e-3)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    p = sub.add_parser(
        "demo",
        help="run a small model + DEM experiment and analyse it",
        description="Run the spring-failure model at four drive speeds and a "
        "short DEM run of the drag cell, write them to --out and "
        "analyse each with the shared pipeline (a few minutes).",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("dragcell-demo"),
        help="output directory (default ./dragcell-demo)",
    )
    p.add_argument("--no-dem", action="store_true", help="skip the DEM part")
    p.add_argument(
        "--force", action="store_true", help="replace the files of an earlier demo in --out"
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the model runs (default 0; the DEM scene has its own)",
    )
    p.set_defaults(func=run_demo)


def demo_files(dem: bool) -> list[str]:
    """Return the names of the files the demo writes into its folder."""
    names = [f"model_v{v:.3g}.h5" for v in DEMO_SPEEDS]
    return names + (["dem_demo.h5", "dem_demo_photoelastic.png"] if dem else [])


def run_demo(args: argparse.Namespace) -> int:
    """Run the demo and print what it measured."""
    dem = not args.no_dem and importlib.util.find_spec("dem_cell.demo") is not None
    for name in demo_files(dem):  # all refused before any work, not one after another
        refuse_existing(args.out / name, args.force)
    args.out.mkdir(parents=True, exist_ok=True)
    print("spring-failure model: n = 10 springs, k0 = 1 N/m, exponential thresholds of mean 0.05 N")
    summaries = []
    for k, v in enumerate(DEMO_SPEEDS):
        model = SpringModel(n=10, k0=1.0, v=v, thresholds=Exponential(0.05))
        cycle = model.mean_interval()
        run = simulate(model, duration=2000 * cycle, sample_dt=cycle / 50, seed=args.seed + k)
        path = write_run(args.out / f"model_v{v:.3g}.h5", run, force=args.force)
        summaries.append(summarize(read_series(path), label=path.name))
        print(human_summary(summaries[-1]))
    print(human_fits(report(summaries)))
    print(f"  (model truth: n k0 = {10 * 1.0:g} N/m; build-up rates identify it exactly)")
    path = None
    if dem:
        from dem_cell.demo import run_demo as run_dem_demo

        print("\nDEM drag cell (short demo scene):")
        # a bar only on a terminal: in a log its carriage returns are hundreds of lines
        path = run_dem_demo(args.out, progress=sys.stderr.isatty(), force=args.force)
        print(human_summary(summarize(read_series(path), label=path.name)))
        from dem_cell.polariscope import save_photoelastic

        png = save_photoelastic(path, args.out / "dem_demo_photoelastic.png")
        print(f"  photoelastic image of its last snapshot: {png} (dragcell show --photoelastic)")
    print(next_steps(args.out, dem=None if path is None else path.name))
    return 0


def next_steps(out: Path, *, dem: str | None) -> str:
    """Suggest analysing the demo's runs again, each source on its own.

    Cross-run fits (k_eff, <F> against ln v) are across drive speeds of one scene; pooling the
    DEM run with the model runs would be refused (:func:`analysis.pipeline.mixed_runs`).

    Examples
    --------
    >>> print(next_steps(Path("d"), dem=None))
    <BLANKLINE>
    run files in d/; analyse them again with
      dragcell analyze d/model_v*.h5    # the model at 4 speeds, with k_eff and <F> against ln v
    """
    lines = [
        "",
        f"run files in {out}/; analyse them again with",
        f"  dragcell analyze {out}/model_v*.h5    # the model at {len(DEMO_SPEEDS)} speeds, "
        "with k_eff and <F> against ln v",
    ]
    if dem is not None:
        lines.append(
            f"  dragcell analyze {out}/{dem}    # the DEM run on its own (one "
            "speed; a DEM rate sweep: dragcell sweep)"
        )
    return "\n".join(lines)
