"""``dragcell model``, ``model-figures`` and ``calibrate``: the spring-failure model."""

from __future__ import annotations

import argparse
from pathlib import Path

from analysis.errors import InputError
from analysis.runfile import refuse_existing
from spring_model.io import write_run
from spring_model.model import SpringModel, simulate
from spring_model.thresholds import LogDecay, parse_law


def register(sub: argparse._SubParsersAction) -> None:
    """Add the model's subcommands."""
    p = sub.add_parser(
        "model",
        help="simulate the spring-failure model (exact, event-driven)",
        description="Simulate the stochastic spring-failure model of section IV "
        "and write the force series to HDF5. Units: SI.",
    )
    add_model_arguments(p)
    p.add_argument("--out", required=True, type=Path, help="output HDF5 file (RUN.h5)")
    p.add_argument("--force", action="store_true", help="replace an existing --out")
    p.set_defaults(func=_run_model)

    f = sub.add_parser(
        "model-figures",
        help="write the paper's model figures (Figs. 21-29)",
        description="Regenerate the paper's model figures (section IV, Figs. "
        "21-29) from the exact model and write them as PNG files.",
    )
    f.add_argument("--out", required=True, type=Path, help="output directory for PNGs")
    f.add_argument("--seed", type=int, default=0, help="root seed of the runs (default 0)")
    f.add_argument("--quick", action="store_true", help="shorter runs (for tests)")
    f.add_argument("--force", action="store_true", help="replace figures already in --out")
    f.set_defaults(func=_run_figures)

    c = sub.add_parser(
        "calibrate",
        help="calibrate the model (n, k0, f0, thresholds, t0) from force series",
        description="Estimate the spring-failure model's parameters (n, k0, "
        "f0, threshold law, decay time t0) from force series with "
        "known drive speeds and write them to JSON.",
    )
    c.add_argument(
        "files",
        nargs="+",
        type=Path,
        metavar="RUN",
        help="run files or gauge logs, each with a known drive speed",
    )
    c.add_argument("--out", required=True, type=Path, help="output JSON (CALIB.json)")
    c.add_argument("--speed", type=float, default=None, help="speed [m/s] for gauge logs")
    c.add_argument("--force-unit", default="gf", help="force unit of gauge logs (default gf)")
    c.add_argument("--blocks", type=int, default=10, help="blocks for standard errors (default 10)")
    c.add_argument(
        "--resolution",
        type=float,
        default=0.0,
        help="force resolution [N]: smaller sample deficits are not failures",
    )
    c.add_argument(
        "--tau1",
        type=float,
        default=None,
        help="microscopic time of the decay law [s] (default: sampling interval)",
    )
    c.add_argument(
        "--simulate",
        type=Path,
        default=None,
        metavar="MODEL.h5",
        help="also simulate the calibrated model like the fastest run",
    )
    c.add_argument(
        "--method",
        choices=("auto", "moments", "coarse"),
        default="auto",
        help="estimator: sample-scale moments, or coarse (mean, std, dx_c) for "
        "noisy DEM/lab series; auto (the default) picks by the fraction of deficit "
        "samples",
    )
    c.add_argument(
        "--per-run",
        action="store_true",
        help="calibrate every file on its own and write a table (JSON + CSV) and a "
        "plot of the parameters against packing fraction and tracer size",
    )
    c.add_argument("--seed", type=int, default=0, help="seed of --simulate (default 0)")
    c.add_argument(
        "--force",
        action="store_true",
        help="replace existing outputs (--out and its .csv/.png, --simulate)",
    )
    c.set_defaults(func=_run_calibrate)


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """Model parameters shared by every command that simulates the model."""
    p.add_argument("--n", type=int, default=10, help="number of springs (default 10)")
    p.add_argument("--k0", type=float, default=1.0, help="spring stiffness [N/m] (default 1)")
    p.add_argument("--v", type=float, default=1e-3, help="drive speed [m/s] (default 1e-3)")
    p.add_argument("--f0", type=float, default=0.0, help="force after a reset [N] (default 0)")
    p.add_argument(
        "--thresholds",
        default="exponential:0.05",
        help="threshold law [N]: uniform:G0,G1 | exponential:MEAN[,OFFSET] | "
        "scipy:NAME:key=value,... (default exponential:0.05)",
    )
    p.add_argument(
        "--t0",
        type=float,
        default=None,
        help="threshold decay time [s] (modification II; off when omitted)",
    )
    p.add_argument(
        "--tau1",
        type=float,
        default=None,
        help="microscopic time of the decay [s] (default: --sample-dt)",
    )
    p.add_argument(
        "--decay-mode",
        choices=("multiplicative", "additive"),
        default="multiplicative",
        help="how the decay acts on the drawn threshold (default multiplicative)",
    )
    p.add_argument("--duration", type=float, default=1e5, help="recorded time [s] (default 1e5)")
    p.add_argument(
        "--sample-dt", type=float, default=0.5, help="sampling interval [s] (default 0.5)"
    )
    p.add_argument(
        "--burn-in",
        type=float,
        default=None,
        help="discarded time before t=0 [s] (default: 10 mean loading intervals)",
    )
    p.add_argument("--seed", type=int, default=0, help="root seed (default 0)")


def model_from_args(args: argparse.Namespace) -> SpringModel:
    """Build (and so validate) the model from parsed arguments."""
    decay = None
    if args.t0 is not None:
        if args.t0 <= args.sample_dt:
            raise InputError(
                f"--t0 = {args.t0:g} s must exceed one sample (--sample-dt = {args.sample_dt:g} s)"
            )
        tau1 = args.sample_dt if args.tau1 is None else args.tau1  # 0 is refused, not a default
        decay = LogDecay(args.t0, tau1, args.decay_mode)
    return SpringModel(
        n=args.n,
        k0=args.k0,
        v=args.v,
        f0=args.f0,
        thresholds=parse_law(args.thresholds),
        decay=decay,
    )


def _run_model(args: argparse.Namespace) -> int:
    model = model_from_args(args)
    if args.out.suffix not in (".h5", ".hdf5"):
        raise InputError(f"--out {args.out}: expected a .h5 file name")
    refuse_existing(args.out, args.force)  # before the work, and again when publishing
    run = simulate(
        model,
        duration=args.duration,
        sample_dt=args.sample_dt,
        seed=args.seed,
        burn_in=args.burn_in,
    )
    path = write_run(args.out, run, force=args.force)
    s = run.series
    print(
        f"wrote {path}: {s.force.size} samples, {run.failures.time.size} failures, "
        f"<F> = {s.force.mean():.4g} N"
    )
    return 0


def _run_calibrate(args: argparse.Namespace) -> int:
    from analysis.readers import read_series
    from experiments.calibration import run_axes, write_json, write_table
    from spring_model.calibrate import calibrate

    if args.out.suffix != ".json":
        raise InputError(f"--out {args.out}: expected a .json file name")
    outputs = [args.out] + ([args.simulate] if args.simulate is not None else [])
    if args.per_run:
        outputs += [args.out.with_suffix(".csv"), args.out.with_suffix(".png")]
    for path in outputs:
        refuse_existing(path, args.force)
    series = [read_series(p, speed=args.speed, force_unit=args.force_unit) for p in args.files]
    opts = {
        "blocks": args.blocks,
        "resolution": args.resolution,
        "tau1": args.tau1,
        "method": args.method,
    }
    if args.per_run:
        rows = [
            {"input": str(p), **run_axes(s), **calibrate([s], **opts).to_dict()}
            for p, s in zip(args.files, series, strict=True)
        ]
        for path in write_table(args.out, rows):
            print(f"wrote {path}")
        return 0
    cal = calibrate(series, **opts)
    write_json(args.out, {**cal.to_dict(), "inputs": [str(p) for p in args.files]})
    print(
        f"n = {cal.n:.3g} +- {cal.n_err:.2g}, k_eff = {cal.k_eff:.4g} +- "
        f"{cal.k_eff_err:.2g} N/m, k0 = "
        f"{cal.k0:.4g} N/m, f0 = {cal.f0:.3g} +- {cal.f0_err:.2g} N, thresholds {cal.law}"
        + (f", t0 = {cal.t0:.3g} s" if cal.t0 else "")
        + f" ({cal.method})\nwrote {args.out}"
    )
    if args.simulate is not None:
        ref = max(series, key=lambda s: s.speed)
        run = simulate(
            cal.model(ref.speed), duration=ref.duration, sample_dt=ref.dt, seed=args.seed
        )
        print(
            f"wrote {write_run(args.simulate, run, force=args.force)} (calibrated model at v = "
            f"{ref.speed:.4g} m/s)"
        )
    return 0


def _run_figures(args: argparse.Namespace) -> int:
    from spring_model.figures import model_figures

    for path in model_figures(args.out, seed=args.seed, quick=args.quick, force=args.force):
        print(f"wrote {path}")
    return 0
