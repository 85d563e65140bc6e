"""``dragcell demo``: a small virtual experiment end to end, in a minute or two.

The spring-failure model at four drive speeds goes through the shared analysis pipeline
(k_eff from the rate peaks across speeds), and -- when the DEM package provides its demo scene
-- a short DEM run of the drag cell goes through exactly the same pipeline.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .analyze import scenes

if TYPE_CHECKING:
    from analysis.pipeline import RunSummary
    from spring_model.model import SpringModel

# The pipeline and the model are imported in the functions that run them: building the
# command line's parser imports this module, and must not pay for them.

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
    from analysis.pipeline import report, summarize
    from analysis.readers import read_series
    from analysis.runfile import refuse_existing
    from spring_model.model import simulate, write_run

    from .formatting import human_fits, human_summary

    dem = not args.no_dem and importlib.util.find_spec("dem_cell.demo") is not None
    for name in demo_files(dem):  # all refused before any work, not one after another
        refuse_existing(args.out / name, args.force)
    args.out.mkdir(parents=True, exist_ok=True)
    print("spring-failure model: n = 10 springs, k0 = 1 N/m, exponential thresholds of mean 0.05 N")
    summaries = []
    for k, v in enumerate(DEMO_SPEEDS):
        model = _model(v)
        cycle = model.mean_interval()
        run = simulate(
            model, duration=2000 * cycle, sample_dt=cycle / PER_CYCLE, seed=args.seed + k
        )
        path = write_run(args.out / f"model_v{v:.3g}.h5", run, force=args.force)
        summaries.append(summarize(read_series(path), label=path.name))
        print(human_summary(summaries[-1]))
    fits = report(summaries, scenes())
    print(human_fits(fits))
    print(explain_model(summaries, fits, finer=_finer_sampling(args.seed)))
    path = None
    if dem:
        from dem_cell.demo import run_demo as run_dem_demo

        print("\nDEM drag cell (short demo scene):")
        # a bar only on a terminal: in a log its carriage returns are hundreds of lines
        path = run_dem_demo(args.out, progress=sys.stderr.isatty(), force=args.force)
        dem = summarize(read_series(path), label=path.name)
        print(human_summary(dem))
        print(explain_dem(dem))
        from dem_cell.demo import save_demo_picture

        png, caption = save_demo_picture(path, args.out / "dem_demo_photoelastic.png")
        print(f"  photoelastic image of its last snapshot: {png} (dragcell show --photoelastic)")
        print(textwrap.indent(textwrap.fill(caption, 92), "    "))
    print(next_steps(args.out, dem=None if path is None else path.name))
    return 0


#: The model of the demo: n springs of stiffness k0 [N/m], exponential thresholds of mean [N].
N_SPRINGS, K0, THRESHOLD_MEAN = 10, 1.0, 0.05
#: Samples per mean failure interval of the demo runs, and the finer sampling it is checked at.
PER_CYCLE = 50


def _model(v: float) -> SpringModel:
    from spring_model.model import SpringModel
    from spring_model.thresholds import Exponential

    return SpringModel(n=N_SPRINGS, k0=K0, v=v, thresholds=Exponential(THRESHOLD_MEAN))


def _finer_sampling(seed: int) -> tuple[float, float]:
    """k_eff (releases, build-ups) [N/m] of the model at two speeds sampled twice as finely."""
    from analysis.pipeline import cross_run, summarize
    from spring_model.model import simulate

    summaries = []
    for k, v in enumerate(DEMO_SPEEDS[1::2]):
        model = _model(v)
        cycle = model.mean_interval()
        run = simulate(
            model, duration=2000 * cycle, sample_dt=cycle / (2 * PER_CYCLE), seed=seed + k
        )
        summaries.append(summarize(run.series))
    fits = cross_run(summaries, scenes())
    return fits["k_eff"], fits["k_eff_buildup"]


def explain_model(
    summaries: list[RunSummary], fits: dict, *, finer: tuple[float, float] | None = None
) -> str:
    """Say why the two k_eff differ and how sure the <F>-against-ln v slope is.

    ``finer`` is (k_eff from releases, from build-ups) [N/m] at half the sample interval.

    Examples
    --------
    Two runs at 1 and 2 mm/s sampled every 1 s and 0.5 s (1 mm of drive per sample), releases
    of 0.06 N lasting 1.1 samples:

    >>> from analysis.pipeline import EventSummary, RunSummary
    >>> def run(v, dt):
    ...     ev = EventSummary(1000, 0.06, 1.1 * dt, 0.055 * v / 1e-3)
    ...     return RunSummary("m", "model", 10**5, dt, v, 0.5, 0.16, 0.28, -2.0, 0.02,
    ...                       (0.01, 0.1), 50.0, 2.0, 0.05, ev, ev)
    >>> fits = {"k_eff": 55.0, "k_eff_buildup": 10.0,
    ...         "mean_vs_log_speed": {"a": 0.5, "b": -0.001, "a_err": 0.03, "b_err": 0.004}}
    >>> text = explain_model([run(1e-3, 1.0), run(2e-3, 0.5)], fits)
    >>> print(text)  # doctest: +NORMALIZE_WHITESPACE
      why two k_eff: the model's truth is n k0 = 10 N/m, and the build-ups, which load all
      springs together over many samples, give it exactly.  A failure is instantaneous, so
      a release lasts about one sample (1.1 on average here) and its rate is its size over
      one sample interval: k_eff from releases ~ mean release size / drive per sample =
      0.06 N / 1 mm = 60 N/m (fitted: 55 N/m).  It measures the sampling, not a stiffness.
      <F> against ln v: slope b = -0.001 +- 0.004 N per e-fold of v, within 0.25 sigma of 0:
      with thresholds that do not age, <F> = n E[g^2]/(2 E[g]) = 0.5 N at every speed
      (renewal theory; measured 0.5 N).  The paper's growth of <F> with ln v needs
      thresholds that decay with age (dragcell model --t0).
    """
    ev = [s.avalanches for s in summaries]
    per_sample = float(
        np.mean([e.mean_duration / s.dt for e, s in zip(ev, summaries, strict=True)])
    )
    drive = float(np.mean([s.speed * s.dt for s in summaries]))  # [m] per sample
    size = float(np.mean([e.mean_size for e in ev]))
    lines = [
        f"why two k_eff: the model's truth is n k0 = {N_SPRINGS * K0:g} N/m, and the "
        "build-ups, which load all springs together over many samples, give it exactly.  A "
        "failure is instantaneous, so a release lasts about one sample "
        f"({per_sample:.2g} on average here) and its rate is its size over one sample "
        f"interval: k_eff from releases ~ mean release size / drive per sample = "
        f"{size:.2g} N / {1e3 * drive:.2g} mm = {size / drive:.2g} N/m (fitted: "
        f"{fits['k_eff']:.3g} N/m).  It measures the sampling, not a stiffness"
        + (
            "."
            if finer is None
            else f": sampled twice as finely, the releases give {finer[0]:.3g} N/m and the "
            f"build-ups still {finer[1]:.3g} N/m."
        )
    ]
    lf = fits.get("mean_vs_log_speed")
    if lf:
        truth = N_SPRINGS * THRESHOLD_MEAN  # n E[g^2] / (2 E[g]) = n m for exponential g
        sigmas = abs(lf["b"]) / lf["b_err"] if lf["b_err"] else float("inf")
        lines.append(
            f"<F> against ln v: slope b = {lf['b']:.2g} +- {lf['b_err']:.2g} N per e-fold of v, "
            f"within {sigmas:.2g} sigma of 0: with thresholds that do not age, <F> = "
            f"n E[g^2]/(2 E[g]) = {truth:.3g} N at every speed (renewal theory; measured "
            f"{np.mean([s.mean for s in summaries]):.3g} N).  The paper's growth of <F> "
            "with ln v needs thresholds that decay with age (dragcell model --t0)."
        )
    return textwrap.indent("\n".join(textwrap.fill(t, 88) for t in lines), "  ")


def explain_dem(s: RunSummary) -> str:
    """Put the DEM run's spectral exponent beside the paper's -2, and say what set its band.

    Examples
    --------
    >>> from analysis.pipeline import EventSummary, RunSummary
    >>> ev = EventSummary(250, 0.014, 0.02, 0.88)
    >>> s = RunSummary("d", "dem", 1572, 0.006, 0.0112, 0.095, 0.043, 0.011, -1.89, 0.13,
    ...                (5.21, 20.8), 0.61, 0.31, 0.0069, ev, ev)
    >>> print(explain_dem(s))  # doctest: +NORMALIZE_WHITESPACE
      spectral exponent -1.89 +- 0.13: 0.85 sigma from the paper's -2 (P ~ 1/f^2 above the
      corner f_c = 1/(2 pi t_c) = 0.26 Hz of an exponentially decaying C(t), paper Sec. III A).
      The band starts at 5.2 Hz, set by the spectral resolution of this short run (8 Welch
      steps), not by the corner; a longer run fits a wider band and a smaller error.
    """
    corner = 1.0 / (2 * np.pi * s.correlation_time)
    sigmas = abs(s.psd_exponent + 2.0) / s.psd_exponent_err
    by_corner = s.psd_band[0] <= 4 * corner * 1.01
    why = (
        "four corners up, clear of the corner"
        if by_corner
        else "the spectral resolution of this short run (8 Welch steps), not by the corner; a "
        "longer run fits a wider band and a smaller error"
    )
    text = (
        f"spectral exponent {s.psd_exponent:.3g} +- {s.psd_exponent_err:.2g}: {sigmas:.2g} "
        "sigma from the paper's -2 (P ~ 1/f^2 above the corner f_c = 1/(2 pi t_c) = "
        f"{corner:.2g} Hz of an exponentially decaying C(t), paper Sec. III A).  The band starts "
        f"at {s.psd_band[0]:.2g} Hz, set by {why}."
    )
    return textwrap.indent(textwrap.fill(text, 88), "  ")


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
