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


def _run_figures(args: argparse.Namespace) -> int:
    from .figures import model_figures

    for path in model_figures(args.out, seed=args.seed, quick=args.quick):
        print(f"wrote {path}")
    return 0
