"""``dragcell analyze`` and ``compare``: the shared pipeline on series and logs."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from analysis.errors import InputError
from analysis.gaugelog import TIME_UNITS, LogFormat
from analysis.series import DEM_TRANSIENT, FORCE_UNITS, StartupCut, startup_cut

# The pipeline, the plots and the producers are imported where they are used: building the
# parser (every command, ``--help`` and ``--version`` too) then costs no scientific stack.


def scenes() -> tuple:
    """Return what makes a run's scene for the fits across runs, as each producer declares it."""
    from dem_cell.runfile import SCENE_IDENTITY as DEM_SCENE
    from spring_model.model import SCENE_IDENTITY as MODEL_SCENE

    return (DEM_SCENE, MODEL_SCENE)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` subcommand."""
    p = sub.add_parser(
        "analyze",
        help="analyse force series (run files or gauge logs)",
        description="Mean, std, spectrum exponent, correlation time/length, "
        "avalanches and build-ups of each series; k_eff across "
        "series at two or more speeds.",
    )
    p.add_argument(
        "files",
        nargs="+",
        type=Path,
        metavar="FILE",
        help="dragcell .h5 run files or CSV/TXT gauge logs (a header naming the columns: "
        "time_s|time_ms|time_us|time, force_N|force_mN|force_gf|force_kgf|force)",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=None,
        help="drive speed at the tracer [m/s], overriding the stored one",
    )
    add_log_arguments(p)
    add_transient_argument(p)
    p.add_argument(
        "--band",
        default=None,
        metavar="FMIN,FMAX",
        help="frequency band [Hz] of the spectral-exponent fit",
    )
    p.add_argument(
        "--resolution",
        type=float,
        default=0.0,
        help="gauge force resolution [N]: smaller steps are flat (default 0)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        metavar="OUT.png",
        help="draw the run's figure sheet (series, P(F/<F>), spectrum with its fit band, "
        "C(dx), release sizes and durations) to this image; one FILE only",
    )
    p.add_argument("--force", action="store_true", help="replace an existing --plot image")
    p.set_defaults(func=_run)

    c = sub.add_parser(
        "compare",
        help="distances between two force series (e.g. DEM, model)",
        description="Shape distances between two force series (e.g. a DEM run "
        "and its calibrated model): KS distances of F/<F> and of "
        "avalanche sizes and durations, the log-spectral distance, "
        "t_c and dx_c ratios; optionally an overlay figure.",
    )
    c.add_argument("a", type=Path, help="first series (e.g. DEM.h5)")
    c.add_argument("b", type=Path, help="second series (e.g. MODEL.h5)")
    c.add_argument("--speed", type=float, default=None, help="speed [m/s] of gauge logs")
    add_log_arguments(c)
    add_transient_argument(c)
    c.add_argument("--out", type=Path, default=None, help="write the overlay figure (PNG)")
    c.add_argument("--force", action="store_true", help="replace an existing --out")
    c.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    c.set_defaults(func=_run_compare)


def add_log_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options that say how to read a gauge log: its columns, units and resampling."""
    p.add_argument(
        "--force-unit",
        default=None,
        choices=sorted(FORCE_UNITS),
        help="force unit of a gauge log's force column when its name carries none (default "
        "gf, grams-force, as in the paper); must agree with a unit in the header",
    )
    p.add_argument(
        "--time-unit",
        default=None,
        choices=sorted(TIME_UNITS),
        help="time unit of a gauge log's time column when its name carries none (default s)",
    )
    p.add_argument(
        "--time-column", default=None, metavar="NAME", help="header name of a log's time column"
    )
    p.add_argument(
        "--force-column", default=None, metavar="NAME", help="header name of a log's force column"
    )
    p.add_argument(
        "--resample",
        action="store_true",
        help="interpolate a log with jittery time stamps (steps within 25%% of the median) "
        "onto a uniform grid instead of refusing it",
    )


def add_transient_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--transient-cm``, the start-up drive left out of the analysis."""
    p.add_argument(
        "--transient-cm",
        type=float,
        default=None,
        metavar="CM",
        help=f"start-up drive left out of the analysis [cm] (default: {100 * DEM_TRANSIENT:g} "
        "of a DEM run, as the sweeps; nothing of model runs and gauge logs)",
    )


def transient_m(args: argparse.Namespace) -> float | None:
    """Return the start-up drive [m] of ``--transient-cm``; ``None``: the default rule."""
    cm = args.transient_cm
    if cm is not None and not (cm >= 0 and cm < 1e4):
        raise InputError(f"--transient-cm {cm:g}: must be in [0, 1e4)")
    return None if cm is None else cm / 100


def analysed(args: argparse.Namespace, series) -> StartupCut:
    """Leave out the start-up ``--transient-cm`` asks for (the default rule without it)."""
    return startup_cut(series, transient_m(args))


def short_run_notes(path, cut: StartupCut) -> list[str]:
    """Warn (stderr) where the analysed series is too short for its statistics; the notes."""
    from analysis.runlength import check_length

    notes = [f"{path}: {n}" for n in check_length(cut.series, startup=cut.transient).notes]
    for note in notes:
        warnings.warn(note, RuntimeWarning, stacklevel=2)
    return notes


def log_format(args: argparse.Namespace) -> LogFormat:
    """Return the :class:`~analysis.gaugelog.LogFormat` the log options ask for."""
    return LogFormat(
        time_column=args.time_column,
        force_column=args.force_column,
        time_unit=args.time_unit,
        force_unit=args.force_unit,
        resample=args.resample,
    )


def _run_compare(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from analysis.atomic import replacing
    from analysis.compare import compare, comparison_figure
    from analysis.jsondata import jsonable
    from analysis.plots import check_image_name
    from analysis.readers import read_series
    from analysis.runfile import refuse_existing

    if args.out is not None:
        check_image_name(args.out)
        refuse_existing(args.out, args.force)
    cuts = [
        analysed(args, read_series(p, speed=args.speed, log=log_format(args)))
        for p in (args.a, args.b)
    ]
    a, b = (cut.series for cut in cuts)
    notes = [
        n for p, cut in zip((args.a, args.b), cuts, strict=True) for n in short_run_notes(p, cut)
    ]
    res = jsonable(asdict(compare(a, b)))
    if args.json:
        res["transient"] = {"a": cuts[0].to_dict(), "b": cuts[1].to_dict()}
        res["notes"] = notes
        print(json.dumps(res, indent=2))
    else:
        for path, cut in zip((args.a, args.b), cuts, strict=True):
            print(f"{path}: {cut.note()}")
        for key, val in res.items():
            print(f"{key:>24} = {val if val is None else f'{val:.4g}'}")
    if args.out is not None:
        fig = comparison_figure(a, b, (args.a.name, args.b.name))
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with replacing(args.out) as tmp:  # under the run lock of --out, whole or not at all
            fig.savefig(tmp, dpi=110, format=args.out.suffix[1:] or None)
        print(f"wrote {args.out}")
    return 0


def _parse_band(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"--band {text!r}: expected FMIN,FMAX in Hz") from None
    return lo, hi


def _run(args: argparse.Namespace) -> int:
    from analysis.pipeline import report, summarize
    from analysis.plots import check_image_name
    from analysis.readers import read_series
    from analysis.runfile import refuse_existing

    from .formatting import human_fits, human_summary

    if args.speed is not None and not args.speed > 0:
        raise InputError(f"--speed = {args.speed} must be > 0 m/s")
    band = _parse_band(args.band)
    if args.plot is not None:  # refuse before any work
        if len(args.files) != 1:
            raise InputError(f"--plot draws one run; got {len(args.files)} files")
        check_image_name(args.plot, "--plot")
        refuse_existing(args.plot, args.force)
    summaries = [
        summarize(
            read_series(p, speed=args.speed, log=log_format(args)),
            label=str(p),
            band=band,
            resolution=args.resolution,
            transient=transient_m(args),
        )
        for p in args.files
    ]
    out = report(summaries, scenes())
    if args.json:
        if out["refused"] is not None:  # stdout is the JSON: say it where a person reads
            print(f"dragcell: warning: no fits across runs: {out['refused']}", file=sys.stderr)
        print(json.dumps(out, indent=2))
    else:
        for s in summaries:
            print(human_summary(s))
        if len(summaries) > 1 or out.get("k_eff") is not None:
            print(human_fits(out))
    if args.plot is not None:
        _write_sheet(args, summaries[0])
    return 0


def _write_sheet(args: argparse.Namespace, summary) -> None:
    from analysis.atomic import replacing
    from analysis.readers import read_series
    from analysis.sheet import run_sheet

    series = read_series(args.files[0], speed=args.speed, force_unit=args.force_unit)
    fig = run_sheet(series, summary, label=args.files[0].name)
    args.plot.parent.mkdir(parents=True, exist_ok=True)
    with replacing(args.plot) as tmp:
        fig.savefig(tmp, dpi=110)
    # stdout may be the JSON object: say where the sheet went where a person reads
    print(f"wrote {args.plot}", file=sys.stderr if args.json else sys.stdout)
