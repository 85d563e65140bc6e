"""``dragcell run``, ``keys``, ``show`` and ``movie``: the DEM subcommands.

``dragcell run SCENE.toml [--set section.key=value ...] --out RUN.h5 [--resume]`` runs a scene
with a progress bar; ``dragcell keys [SECTION]`` lists the scene keys (``docs/scene.md``);
``dragcell show RUN.h5 [--snapshot K] [--photoelastic] --out FILE.png`` draws a snapshot (force
network, or the polariscope image); ``dragcell movie RUN.h5 --out cell.gif`` animates every
snapshot above the gauge force; ``dragcell slide-hold-slide SCENE --holds T1 T2 ...
--slide-s S --window-s W --out FILE.json [--cost]`` measures ageing (:mod:`dem_cell.hold`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from analysis.errors import InputError
from dem_cell.scene import load_scene


def _scene_arguments(parser) -> None:
    """Add the scene file and its repeatable ``--set`` overrides, as ``run`` takes them."""
    parser.add_argument("scene", type=Path, help="scene TOML file (see scenes/)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scene key (repeatable)",
    )


def register(subparsers) -> None:
    """Add the ``run``, ``slide-hold-slide``, ``keys``, ``show`` and ``movie`` subcommands."""
    run = subparsers.add_parser(
        "run",
        help="run a DEM scene of the drag cell to an HDF5 file",
        description="Run a DEM scene (TOML) and write the gauge force "
        "series, snapshots and force chains to HDF5.",
    )
    _scene_arguments(run)
    run.add_argument("--out", type=Path, required=True, help="run file to write (HDF5)")
    run.add_argument(
        "--resume",
        action="store_true",
        help="continue the interrupted run OUT.part from its last checkpoint",
    )
    run.add_argument(
        "--force",
        action="store_true",
        help="start over although an unfinished run OUT.part is there, and replace "
        "an existing OUT when the run completes",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(func=run_command)
    shs = subparsers.add_parser(
        "slide-hold-slide",
        help="ageing: hold the plate for t_w, restart, record the force peak against t_w",
        description="Run the slide-hold-slide protocol (dem_cell.hold) on a scene and write "
        "the restart peaks against the hold time as JSON; --cost prints the estimate only.",
    )
    _scene_arguments(shs)
    shs.add_argument("--holds", type=float, nargs="+", required=True, help="hold times t_w [s]")
    shs.add_argument("--slide-s", type=float, required=True, help="drive before the holds [s]")
    shs.add_argument("--window-s", type=float, required=True, help="restart window [s]")
    shs.add_argument(
        "--sample-steps", type=int, default=10, help="steps between force samples (default 10)"
    )
    shs.add_argument("--out", type=Path, help="result JSON (required unless --cost)")
    shs.add_argument("--cost", action="store_true", help="print the cost estimate and stop")
    shs.add_argument("--force", action="store_true", help="replace an existing OUT")
    shs.set_defaults(func=slide_hold_slide_command)
    keys = subparsers.add_parser(
        "keys",
        help="list the scene keys: default, SI field, unit, allowed range, meaning",
        description="Print the table of every scene key (as in docs/scene.md), or of one section.",
    )
    keys.add_argument("section", nargs="?", help="one section, e.g. tracer")
    keys.set_defaults(func=keys_command)
    show = subparsers.add_parser(
        "show",
        help="draw the cell and force network of a DEM run",
        description="Draw disks, tracer, pins and the contact force "
        "network (line width ~ force) of one snapshot.",
    )
    show.add_argument("run", type=Path, help="DEM run file (.h5 or .h5.part)")
    show.add_argument(
        "--snapshot",
        type=int,
        default=None,
        metavar="K",
        help="snapshot index (default: the last; negative counts from the end)",
    )
    show.add_argument(
        "--out",
        type=Path,
        required=True,
        help="image file (.png, .pdf, .svg; .png with --photoelastic)",
    )
    show.add_argument(
        "--photoelastic",
        action="store_true",
        help="dark-field circular-polariscope image of every disk from its "
        "contact forces (docs/photoelastic.md)",
    )
    _photoelastic_options(show)
    show.add_argument(
        "--around",
        default=None,
        metavar="tracer",
        help="with --photoelastic: crop a square around the tracer",
    )
    show.add_argument(
        "--radius-cm",
        type=float,
        default=None,
        metavar="R",
        help="half-width of the --around crop [cm]",
    )
    show.add_argument(
        "--colour",
        "--color",
        dest="colour",
        action="store_true",
        help="with --photoelastic: white light as three wavelengths (RGB)",
    )
    show.add_argument("--force", action="store_true", help="replace an existing --out")
    show.set_defaults(func=show_command)
    movie = subparsers.add_parser(
        "movie",
        help="animate every snapshot of a DEM run",
        description="Every snapshot as one animation (GIF via "
        "Pillow, MP4 via ffmpeg if installed), the gauge force "
        "series below with a cursor at the snapshot's time.",
    )
    movie.add_argument("run", type=Path, help="DEM run file (.h5 or .h5.part)")
    movie.add_argument("--out", type=Path, required=True, help="animation (.gif or .mp4)")
    movie.add_argument(
        "--photoelastic",
        action="store_true",
        help="frames are polariscope images instead of the force network",
    )
    movie.add_argument("--fps", type=float, default=4.0, help="frames per second (default 4)")
    _photoelastic_options(movie, pixels=600)
    movie.add_argument("--no-progress", action="store_true", help="no progress bar")
    movie.add_argument("--force", action="store_true", help="replace an existing --out")
    movie.set_defaults(func=movie_command)


def keys_command(args: argparse.Namespace) -> int:
    """Print the reference table of the scene keys (all, or one section's)."""
    from dem_cell.schema import SceneError, did_you_mean, markdown
    from dem_cell.sections import SCHEMA

    if args.section is not None and args.section not in SCHEMA:
        raise SceneError(
            f"keys: unknown section '{args.section}'{did_you_mean(args.section, SCHEMA)}"
        )
    sections = [args.section] if args.section else list(SCHEMA)
    print(markdown({name: SCHEMA[name] for name in sections}), end="")
    return 0


def _photoelastic_options(parser: argparse.ArgumentParser, pixels: int = 1200) -> None:
    from dem_cell.photoelastic import FRINGE_CONSTANT
    from dem_cell.polariscope import PIXEL_RANGE

    parser.add_argument(
        "--fringe-constant",
        type=float,
        default=None,
        metavar="F_SIGMA",
        help="with --photoelastic: stress-optic coefficient f_sigma [N/m] "
        f"(default {FRINGE_CONSTANT:g}, a PSM-4-class polymer)",
    )
    parser.add_argument(
        "--pixels",
        type=int,
        default=None,
        metavar="N",
        help=f"with --photoelastic: image side [px] ({PIXEL_RANGE[0]}.."
        f"{PIXEL_RANGE[1]}, default {pixels})",
    )
    parser.set_defaults(default_pixels=pixels)


def _photoelastic_args(args: argparse.Namespace) -> dict:
    """Pixels and fringe constant (defaults filled in); photoelastic options need the flag."""
    from dem_cell.photoelastic import FRINGE_CONSTANT

    names = ("pixels", "fringe_constant", "around", "radius_cm", "colour")
    given = [
        f"--{n.replace('_', '-')}" for n in names if getattr(args, n, None) not in (None, False)
    ]
    if given and not args.photoelastic:
        raise InputError(f"{given[0]} needs --photoelastic")
    return {
        "pixels": args.default_pixels if args.pixels is None else args.pixels,
        "fringe_constant": FRINGE_CONSTANT
        if args.fringe_constant is None
        else args.fringe_constant,
    }


def run_command(args: argparse.Namespace) -> int:
    """Run a scene (handler of ``dragcell run``)."""
    from dem_cell.runner import run_scene

    scene = load_scene(args.scene, args.overrides)
    path = run_scene(
        scene,
        args.out,
        resume=args.resume,
        force=args.force,
        progress=not args.no_progress and sys.stderr.isatty(),
    )
    print(f"wrote {path}")
    return 0


def slide_hold_slide_command(args: argparse.Namespace) -> int:
    """Run or price the slide-hold-slide protocol (handler of ``dragcell slide-hold-slide``)."""
    import json
    from dataclasses import asdict

    from analysis.atomic import write_atomic
    from analysis.jsondata import jsonable
    from dem_cell.hold import protocol_cost, slide_hold_slide

    scene = load_scene(args.scene, args.overrides)
    cost = protocol_cost(scene, args.holds, slide=args.slide_s, window=args.window_s)
    print(
        f"{cost.steps} steps, {cost.disks} disks, ~{cost.core_hours:.3g} core-h "
        "(estimate: dem_cell.cost, the sliding throughput)"
    )
    if args.cost:
        return 0
    if args.out is None:
        raise InputError("--out is required unless --cost")
    if args.out.exists() and not args.force:
        raise InputError(f"{args.out} exists; use --force to replace it")
    r = slide_hold_slide(
        scene, args.holds, slide=args.slide_s, window=args.window_s, sample_steps=args.sample_steps
    )
    data = asdict(r) | {
        "change": r.change,
        "flat": r.flat,
        "excess": r.excess,
        "relaxation_change": r.relaxation_change,
    }
    data["units"] = {
        "hold": "s",
        "peak": "N",
        "steady": "N",
        "steady_peak": "N",
        "noise": "N",
        "window": "s",
        "slope": "N/decade",
        "change": "N",
        "excess": "N",
        "stopped": "N",
        "held": "N",
        "relaxation": "N/decade",
        "relaxation_change": "N",
    }
    data["scene"] = str(args.scene)
    data["overrides"] = args.overrides
    data["scene_table"] = scene.table
    write_atomic(args.out, json.dumps(jsonable(data), indent=1))
    print(
        f"wrote {args.out}: peak change over the holds {r.change:.3g} N against noise "
        f"{r.noise:.3g} N: "
        + ("flat" if r.flat else "changes with t_w")
        + f"; held force changes by {r.relaxation_change:.3g} N over the holds"
    )
    return 0


def show_command(args: argparse.Namespace) -> int:
    """Draw a snapshot (handler of ``dragcell show``)."""
    from analysis.plots import check_image_name
    from analysis.runfile import refuse_existing
    from dem_cell.picture import save_picture
    from dem_cell.polariscope import save_photoelastic

    check_image_name(args.out)
    refuse_existing(args.out, args.force)
    options = _photoelastic_args(args)
    if args.photoelastic:
        out = save_photoelastic(
            args.run,
            args.out,
            args.snapshot,
            around=args.around,
            radius_cm=args.radius_cm,
            colour=args.colour,
            **options,
        )
    else:
        out = save_picture(args.run, args.out, args.snapshot)
    print(f"wrote {out}")
    return 0


def movie_command(args: argparse.Namespace) -> int:
    """Animate a run (handler of ``dragcell movie``)."""
    from analysis.runfile import refuse_existing
    from dem_cell.movie import write_movie

    refuse_existing(args.out, args.force)
    movie = write_movie(
        args.run,
        args.out,
        photoelastic=args.photoelastic,
        fps=args.fps,
        progress=not args.no_progress and sys.stderr.isatty(),
        **_photoelastic_args(args),
    )
    print(f"wrote {movie.path} ({movie.frames} frames, {movie.writer})")
    return 0
