"""``dragcell model`` and ``dragcell model-figures``."""

from __future__ import annotations

import argparse
from pathlib import Path

from analysis.errors import InputError
from analysis.io import write_series

from .model import ModelRun, SpringModel, simulate
from .thresholds import LogDecay, parse_law


def register(sub: argparse._SubParsersAction) -> None:
    """Add the model's subcommands."""
    p = sub.add_parser("model", help="simulate the spring-failure model (exact, event-driven)",
                       description="Simulate the stochastic spring-failure model of section IV "
                                   "and write the force series to HDF5. Units: SI.")
    add_model_arguments(p)
    p.add_argument("--out", required=True, type=Path, help="output HDF5 file (RUN.h5)")
    p.set_defaults(func=_run_model)

    f = sub.add_parser("model-figures", help="write the paper's model figures (Figs. 21-29)")
    f.add_argument("--out", required=True, type=Path, help="output directory for PNGs")
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--quick", action="store_true", help="shorter runs (for tests)")
    f.set_defaults(func=_run_figures)

    c = sub.add_parser("calibrate", help="calibrate the model (n, k0, f0, thresholds, t0) "
                                         "from force series")
    c.add_argument("files", nargs="+", type=Path, metavar="RUN",
                   help="run files or gauge logs, each with a known drive speed")
    c.add_argument("--out", required=True, type=Path, help="output JSON (CALIB.json)")
    c.add_argument("--speed", type=float, default=None, help="speed [m/s] for gauge logs")
    c.add_argument("--force-unit", default="gf", help="force unit of gauge logs (gf)")
    c.add_argument("--blocks", type=int, default=10, help="blocks for standard errors (10)")
    c.add_argument("--resolution", type=float, default=0.0,
                   help="force resolution [N]: smaller sample deficits are not failures")
    c.add_argument("--tau1", type=float, default=None,
                   help="microscopic time of the decay law [s] (default: sampling interval)")
    c.add_argument("--simulate", type=Path, default=None, metavar="MODEL.h5",
                   help="also simulate the calibrated model like the fastest run")
    c.add_argument("--seed", type=int, default=0)
    c.set_defaults(func=_run_calibrate)


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """Model parameters shared by every command that simulates the model."""
    p.add_argument("--n", type=int, default=10, help="number of springs (default 10)")
    p.add_argument("--k0", type=float, default=1.0, help="spring stiffness [N/m] (default 1)")
    p.add_argument("--v", type=float, default=1e-3, help="drive speed [m/s] (default 1e-3)")
    p.add_argument("--f0", type=float, default=0.0, help="force after a reset [N] (default 0)")
    p.add_argument("--thresholds", default="exponential:0.05",
                   help="threshold law [N]: uniform:G0,G1 | exponential:MEAN[,OFFSET] | "
                        "scipy:NAME:key=value,... (default exponential:0.05)")
    p.add_argument("--t0", type=float, default=None,
                   help="threshold decay time [s] (modification II; off when omitted)")
    p.add_argument("--tau1", type=float, default=None,
                   help="microscopic time of the decay [s] (default: --sample-dt)")
    p.add_argument("--decay-mode", choices=("multiplicative", "additive"),
                   default="multiplicative", help="how the decay acts on the drawn threshold")
    p.add_argument("--duration", type=float, default=1e5, help="recorded time [s] (1e5)")
    p.add_argument("--sample-dt", type=float, default=0.5, help="sampling interval [s] (0.5)")
    p.add_argument("--burn-in", type=float, default=None,
                   help="discarded time before t=0 [s] (default: 10 mean loading intervals)")
    p.add_argument("--seed", type=int, default=0, help="root seed (default 0)")


def model_from_args(args: argparse.Namespace) -> SpringModel:
    """Build (and so validate) the model from parsed arguments."""
    decay = None
    if args.t0 is not None:
        if args.t0 <= args.sample_dt:
            raise InputError(f"--t0 = {args.t0:g} s must exceed one sample "
                             f"(--sample-dt = {args.sample_dt:g} s)")
        decay = LogDecay(args.t0, args.tau1 or args.sample_dt, args.decay_mode)
    return SpringModel(n=args.n, k0=args.k0, v=args.v, f0=args.f0,
                       thresholds=parse_law(args.thresholds), decay=decay)


def write_run(path: Path, run: ModelRun) -> Path:
    """Write a model run: the series plus every failure event under ``/model/failures``."""
    f = run.failures
    return write_series(path, run.series, groups={"model/failures": {
        "time": (f.time, "s"), "spring": (f.spring, "1"), "force": (f.force, "N"),
        "age": (f.age, "s")}})


def _run_model(args: argparse.Namespace) -> int:
    model = model_from_args(args)
    if args.out.suffix not in (".h5", ".hdf5"):
        raise InputError(f"--out {args.out}: expected a .h5 file name")
    run = simulate(model, duration=args.duration, sample_dt=args.sample_dt, seed=args.seed,
                   burn_in=args.burn_in)
    path = write_run(args.out, run)
    s = run.series
    print(f"wrote {path}: {s.force.size} samples, {run.failures.time.size} failures, "
          f"<F> = {s.force.mean():.4g} N")
    return 0


def _run_calibrate(args: argparse.Namespace) -> int:
    import json
    import os

    from analysis.io import read_series

    from .calibrate import calibrate

    if args.out.suffix != ".json":
        raise InputError(f"--out {args.out}: expected a .json file name")
    series = [read_series(p, speed=args.speed, force_unit=args.force_unit) for p in args.files]
    cal = calibrate(series, blocks=args.blocks, resolution=args.resolution, tau1=args.tau1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(args.out.name + ".part")
    tmp.write_text(json.dumps({**cal.to_dict(), "inputs": [str(p) for p in args.files]},
                              indent=2))
    os.replace(tmp, args.out)
    print(f"n = {cal.n:.3g} +- {cal.n_err:.2g}, k_eff = {cal.k_eff:.4g} N/m, k0 = "
          f"{cal.k0:.4g} N/m, f0 = {cal.f0:.3g} +- {cal.f0_err:.2g} N, thresholds {cal.law}"
          + (f", t0 = {cal.t0:.3g} s" if cal.t0 else "") + f"\nwrote {args.out}")
    if args.simulate is not None:
        ref = max(series, key=lambda s: s.speed)
        run = simulate(cal.model(ref.speed), duration=ref.duration, sample_dt=ref.dt,
                       seed=args.seed)
        print(f"wrote {write_run(args.simulate, run)} (calibrated model at v = "
              f"{ref.speed:.4g} m/s)")
    return 0


def _run_figures(args: argparse.Namespace) -> int:
    from .figures import model_figures

    for path in model_figures(args.out, seed=args.seed, quick=args.quick):
        print(f"wrote {path}")
    return 0
