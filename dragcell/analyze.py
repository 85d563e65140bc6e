"""``dragcell analyze``, ``gamma-c`` and ``compare``: the shared pipeline on series and logs."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from analysis.atomic import replacing
from analysis.errors import InputError
from analysis.pipeline import report, summarize
from analysis.plots import check_image_name
from analysis.readers import read_series
from analysis.runfile import refuse_existing
from analysis.series import FORCE_UNITS

from .formatting import human_fits, human_summary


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
        help="dragcell .h5 run files or CSV/TXT gauge logs (time_s, force)",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=None,
        help="drive speed at the tracer [m/s], overriding the stored one",
    )
    p.add_argument(
        "--force-unit",
        default="gf",
        choices=sorted(FORCE_UNITS),
        help="force unit of gauge logs (default gf, grams-force, as in the paper)",
    )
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
    p.set_defaults(func=_run)

    g = sub.add_parser(
        "gamma-c",
        help="fit gamma_c and beta to a table of (gamma, <F>)",
        description="The paper's fit: <F> linear in gamma below gamma_c, "
        "F_c + d (gamma - gamma_c)^beta above; 95% intervals from a "
        "case bootstrap.",
    )
    g.add_argument(
        "table",
        type=Path,
        help="CSV/TXT with columns gamma, mean force "
        "[, sigma] (any force unit; results in that unit)",
    )
    g.add_argument("--n-boot", type=int, default=200, help="bootstrap resamples (default 200)")
    g.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    g.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    g.set_defaults(func=_run_gamma_c)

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
    c.add_argument(
        "--force-unit",
        default="gf",
        choices=sorted(FORCE_UNITS),
        help="force unit of gauge logs (default gf)",
    )
    c.add_argument("--out", type=Path, default=None, help="write the overlay figure (PNG)")
    c.add_argument("--force", action="store_true", help="replace an existing --out")
    c.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    c.set_defaults(func=_run_compare)


def _run_compare(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from analysis.compare import compare, comparison_figure
    from analysis.jsondata import jsonable

    if args.out is not None:
        check_image_name(args.out)
        refuse_existing(args.out, args.force)
    a, b = (read_series(p, speed=args.speed, force_unit=args.force_unit) for p in (args.a, args.b))
    res = jsonable(asdict(compare(a, b)))
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for key, val in res.items():
            print(f"{key:>24} = {val if val is None else f'{val:.4g}'}")
    if args.out is not None:
        fig = comparison_figure(a, b, (args.a.name, args.b.name))
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with replacing(args.out) as tmp:  # under the run lock of --out, whole or not at all
            fig.savefig(tmp, dpi=110, format=args.out.suffix[1:] or None)
        print(f"wrote {args.out}")
    return 0


def _run_gamma_c(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from analysis.critical import MIN_BOOT, gamma_c_fit
    from analysis.readers import read_table

    if args.n_boot < MIN_BOOT:
        raise InputError(
            f"--n-boot {args.n_boot} must be >= {MIN_BOOT}: a 95 % percentile interval needs "
            f"at least one resample beyond each of its 2.5 % tails ({MIN_BOOT} x 2.5 % = 1)"
        )
    cols = read_table(args.table, min_columns=2)
    sigma = cols[2] if len(cols) > 2 else None
    fit = gamma_c_fit(cols[0], cols[1], sigma=sigma, n_boot=args.n_boot, seed=args.seed)
    if args.json:
        print(json.dumps(asdict(fit), indent=2))
    else:
        print(
            f"gamma_c = {fit.gamma_c:.4f}  (95% CI {fit.gamma_c_ci[0]:.4f}-"
            f"{fit.gamma_c_ci[1]:.4f})\nbeta    = {fit.beta:.3f}  (95% CI "
            f"{fit.beta_ci[0]:.3f}-{fit.beta_ci[1]:.3f})\n"
            f"F = {fit.slope:.4g} gamma + {fit.intercept:.4g} below; "
            f"{fit.F_c:.4g} + {fit.d:.4g} (gamma - gamma_c)^beta above "
            f"(rms residual {fit.residual_rms:.3g})"
        )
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
    if args.speed is not None and not args.speed > 0:
        raise InputError(f"--speed = {args.speed} must be > 0 m/s")
    band = _parse_band(args.band)
    summaries = [
        summarize(
            read_series(p, speed=args.speed, force_unit=args.force_unit),
            label=str(p),
            band=band,
            resolution=args.resolution,
        )
        for p in args.files
    ]
    out = report(summaries)
    if args.json:
        if out["refused"] is not None:  # stdout is the JSON: say it where a person reads
            print(f"dragcell: warning: no fits across runs: {out['refused']}", file=sys.stderr)
        print(json.dumps(out, indent=2))
    else:
        for s in summaries:
            print(human_summary(s))
        if len(summaries) > 1 or out.get("k_eff") is not None:
            print(human_fits(out))
    return 0
