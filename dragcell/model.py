"""``dragcell model``, ``model-figures`` and ``calibrate``: the spring-failure model."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from analysis.errors import InputError
from analysis.runfile import refuse_existing

if TYPE_CHECKING:
    from spring_model.model import SpringModel

# The model is imported in the functions that run it: building the command line's parser
# imports this module, and must not pay for the scientific stack.

from .analyze import (
    add_log_arguments,
    add_transient_argument,
    analysed,
    log_format,
    short_run_notes,
)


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
    add_log_arguments(c)
    add_transient_argument(c)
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
    c.add_argument(
        "--by-simulation",
        action="store_true",
        help="calibrate by simulation: fit n, k_eff, the mean threshold excess and f0 >= 0 "
        "so that the model, read through the runs' gauge and sampled like them, has their "
        "summaries (spring_model.simulated); the moment estimate is the start",
    )
    c.add_argument(
        "--verdict",
        action="store_true",
        help="with --by-simulation and >= 3 runs of one condition: simulate two new model "
        "series per run and judge its distances to the runs against the runs' distances to "
        "each other (analysis.compare.replica_verdict)",
    )
    c.add_argument(
        "--reps",
        type=int,
        default=2,
        help="model series per run in each evaluation of --by-simulation (default 2)",
    )
    c.add_argument(
        "--seed", type=int, default=0, help="seed of --simulate and --by-simulation (default 0)"
    )
    add_gauge_arguments(c)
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
    p.add_argument(
        "--v",
        type=float,
        default=None,
        help="drive speed [m/s] (default 1e-3); with --gauge-from, that run's speed",
    )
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
    p.add_argument(
        "--reform-length",
        type=float,
        default=0.0,
        help="mean drive length [m] a failed chain stays absent before a new one forms "
        "(exponential; default 0: at once, the paper's model)",
    )
    p.add_argument("--duration", type=float, default=1e5, help="recorded time [s] (default 1e5)")
    p.add_argument(
        "--sample-dt",
        type=float,
        default=None,
        help="sampling interval [s] (default 0.5); with --gauge-from, that run's",
    )
    p.add_argument(
        "--burn-in",
        type=float,
        default=None,
        help="discarded time before t=0 [s] (default: 10 mean loading intervals)",
    )
    p.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    add_gauge_arguments(p)


def add_gauge_arguments(p: argparse.ArgumentParser) -> None:
    """Add the gauge options: a DEM run's gauge, or three explicit keys."""
    g = p.add_argument_group(
        "gauge",
        "read the model's chain force through a damped linear gauge, integrated exactly "
        "(analysis.gauge), as the DEM reads its tracer's; default: no gauge (the bare sum)",
    )
    g.add_argument(
        "--gauge-from",
        type=Path,
        default=None,
        metavar="RUN.h5",
        help="the gauge of this DEM run (its stored scene: tracer + gauge mass, stiffness, "
        "damping ratio)",
    )
    g.add_argument("--gauge-mass-g", type=float, default=None, help="moving mass [g]")
    g.add_argument("--gauge-stiffness", type=float, default=None, help="stiffness [N/m]")
    g.add_argument(
        "--gauge-damping-ratio", type=float, default=None, help="damping ratio [1] (> 0)"
    )


def gauge_from_args(args: argparse.Namespace):
    """Return ``(Gauge or None, DEM run speed [m/s] or None, its sample interval [s] or None)``."""
    from analysis.gauge import Gauge

    keys = (args.gauge_mass_g, args.gauge_stiffness, args.gauge_damping_ratio)
    given = [k is not None for k in keys]
    if args.gauge_from is not None:
        if any(given):
            raise InputError(
                "--gauge-from and --gauge-mass-g/--gauge-stiffness/--gauge-damping-ratio "
                "exclude each other; give one"
            )
        from analysis.readers import read_series
        from dem_cell.runfile import stored_scene

        series = read_series(args.gauge_from)
        if series.source != "dem":
            raise InputError(
                f"--gauge-from {args.gauge_from}: not a DEM run (source "
                f"{series.source!r}); it stores no gauge"
            )
        scene = stored_scene(args.gauge_from)
        gauge = Gauge(scene.tracer_mass, scene.gauge.stiffness, scene.gauge.damping_ratio)
        return gauge, series.speed, series.dt
    if any(given) and not all(given):
        raise InputError(
            "--gauge-mass-g, --gauge-stiffness and --gauge-damping-ratio go together; "
            "give all three (or --gauge-from RUN.h5)"
        )
    if not any(given):
        return None, None, None
    for name, value in zip(("--gauge-mass-g", "--gauge-stiffness"), keys[:2], strict=True):
        if not (value > 0 and value < float("inf")):
            raise InputError(f"{name} = {value} must be > 0")
    if not (0 < keys[2] <= 100):
        raise InputError(f"--gauge-damping-ratio = {keys[2]} must be in (0, 100]")
    return Gauge(keys[0] * 1e-3, keys[1], keys[2]), None, None


def model_from_args(args: argparse.Namespace) -> SpringModel:
    """Build (and so validate) the model from parsed arguments."""
    from spring_model.model import SpringModel
    from spring_model.thresholds import LogDecay, parse_law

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
        reform_length=args.reform_length,
    )


def _run_model(args: argparse.Namespace) -> int:
    from spring_model.model import simulate, write_run

    if args.out.suffix not in (".h5", ".hdf5"):
        raise InputError(f"--out {args.out}: expected a .h5 file name")
    gauge, run_speed, run_dt = gauge_from_args(args)
    # the model's force depends on the displacement v t, the gauge's response on time: read
    # like a DEM run, the model takes that run's speed and sampling (0.09 mm of drive)
    args.v = args.v if args.v is not None else run_speed or 1e-3
    args.sample_dt = args.sample_dt if args.sample_dt is not None else run_dt or 0.5
    model = model_from_args(args)
    refuse_existing(args.out, args.force)  # before the work, and again when publishing
    run = simulate(
        model,
        duration=args.duration,
        sample_dt=args.sample_dt,
        seed=args.seed,
        burn_in=args.burn_in,
        gauge=gauge,
    )
    path = write_run(args.out, run, force=args.force)
    s = run.series
    through = "" if gauge is None else f", read through a {gauge.resonance:.3g} Hz gauge"
    print(
        f"wrote {path}: {s.force.size} samples, {run.failures.time.size} failures, "
        f"<F> = {s.force.mean():.4g} N{through}"
    )
    return 0


def _run_calibrate(args: argparse.Namespace) -> int:
    from analysis.compare import replica_verdict
    from analysis.readers import read_series
    from experiments.calibration_table import run_axes, write_json, write_table
    from spring_model.calibrate import calibrate
    from spring_model.model import simulate, write_run
    from spring_model.simulated import calibrate_by_simulation, simulate_like

    if args.out.suffix != ".json":
        raise InputError(f"--out {args.out}: expected a .json file name")
    outputs = [args.out] + ([args.simulate] if args.simulate is not None else [])
    if args.per_run:
        outputs += [args.out.with_suffix(".csv"), args.out.with_suffix(".png")]
    for path in outputs:
        refuse_existing(path, args.force)
    cuts = [
        analysed(args, read_series(p, speed=args.speed, log=log_format(args))) for p in args.files
    ]
    series = [cut.series for cut in cuts]
    for path, cut in zip(args.files, cuts, strict=True):
        print(f"{path}: {cut.note()}")
    short = [n for p, cut in zip(args.files, cuts, strict=True) for n in short_run_notes(p, cut)]
    opts = {
        "blocks": args.blocks,
        "resolution": args.resolution,
        "tau1": args.tau1,
        "method": args.method,
    }
    gauge, _, _ = gauge_from_args(args)
    if args.verdict and not (args.by_simulation and len(args.files) >= 3):
        raise InputError("--verdict needs --by-simulation and >= 3 runs of one condition")
    if args.per_run:
        if args.by_simulation:
            raise InputError("--per-run and --by-simulation exclude each other (fit one condition)")
        rows = [
            {
                "input": str(p),
                "transient_m": cut.transient,
                **run_axes(cut.series),
                **calibrate([cut.series], **opts).to_dict(),
            }
            for p, cut in zip(args.files, cuts, strict=True)
        ]
        for path in write_table(args.out, rows):
            print(f"wrote {path}")
        return 0
    cal = calibrate(series, **opts)
    out = {**cal.to_dict(), "inputs": [str(p) for p in args.files]}
    ref = max(series, key=lambda s: s.speed)
    if args.by_simulation:
        gauge = gauge or _inputs_gauge(series, args.files)
        fit = calibrate_by_simulation(
            series, gauge=gauge, reps=args.reps, seed=args.seed, start=cal
        )
        out = {**fit.to_dict(), "inputs": [str(p) for p in args.files]}
        model, cal = fit.model(ref.speed), fit.to_calibration()
        if args.verdict:
            # two new model series per run: enough relabellings for the Bonferroni level
            like = simulate_like(fit, series * 2, gauge=gauge, seed=args.seed + 1000)
            out["verdict"] = replica_verdict(series, like).to_dict()
            print(f"reproduces the runs within their own scatter: {out['verdict']['reproduces']}")
    elif args.simulate is not None:
        model = cal.model(ref.speed)  # refuses f0 < 0, before anything is written
    out["transient"] = [cut.to_dict() for cut in cuts]
    if short:  # the errors above rest on too little data: said next to them
        notes = out.get("notes")
        if isinstance(notes, dict) or notes is None:
            out["notes"] = {**(notes or {}), "run_length": short}
        else:
            out["run_length_notes"] = short
    write_json(args.out, out)
    print(
        f"n = {cal.n:.3g} +- {cal.n_err:.2g}, k_eff = {cal.k_eff:.4g} +- "
        f"{cal.k_eff_err:.2g} N/m, k0 = "
        f"{cal.k0:.4g} N/m, f0 = {cal.f0:.3g} +- {cal.f0_err:.2g} N, thresholds {cal.law}"
        + (f", t0 = {cal.t0:.3g} s" if cal.t0 else "")
        + f" ({cal.method})\nwrote {args.out}"
    )
    if args.simulate is not None:
        run = simulate(model, duration=ref.duration, sample_dt=ref.dt, seed=args.seed, gauge=gauge)
        print(
            f"wrote {write_run(args.simulate, run, force=args.force)} (calibrated model at v = "
            f"{ref.speed:.4g} m/s)"
        )
    return 0


def _inputs_gauge(series, files):
    """Return the gauge the input runs share (DEM runs store theirs); ``None`` for others."""
    from analysis.gauge import Gauge

    if any(s.source != "dem" for s in series):
        return None
    gauges = [
        Gauge.from_parameters(s.parameters, str(p)) for s, p in zip(series, files, strict=True)
    ]
    if len(set(gauges)) > 1:
        raise InputError(
            "the runs have different gauges; give the one to read the model through "
            "(--gauge-from RUN.h5 or --gauge-mass-g/--gauge-stiffness/--gauge-damping-ratio)"
        )
    return gauges[0]


def _run_figures(args: argparse.Namespace) -> int:
    from spring_model.paper_figures import model_figures

    for path in model_figures(args.out, seed=args.seed, quick=args.quick, force=args.force):
        print(f"wrote {path}")
    return 0
