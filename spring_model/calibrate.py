r"""Calibrating the spring-failure model from force series (DEM, model, or a lab gauge).

:func:`calibrate` takes k_eff = n k0 from the build-up rate peaks, then n, f0 and the threshold
law from one of the estimators of :mod:`spring_model.estimators` (method of moments, or the
coarse-grained estimator), and the decay time t0 where the runs show a rate dependence
(:mod:`spring_model.decay_fit`); the result is a :class:`~spring_model.calibration.Calibration`.

Uncertainties are batch means: the series is cut into ``blocks`` contiguous pieces, every
estimate is repeated on each, and the standard error is std / sqrt(blocks).  k_eff is the
exception: from three or more speeds, the standard error of its slope; from one or two, a
bootstrap of the build-up events (``notes["k_eff_err"]`` says which).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from analysis import avalanches
from analysis.errors import InputError
from analysis.series import ForceSeries

from .calibration import Calibration
from .decay_fit import fit_decay
from .estimators import block_estimates, coarse_blocks, stats

#: Bootstrap resamples of the build-up events behind the k_eff error at one or two speeds.
K_EFF_RESAMPLES = 200


def calibrate(
    series: list[ForceSeries],
    *,
    blocks: int = 10,
    resolution: float = 0.0,
    families: tuple[str, ...] = ("exponential", "uniform"),
    tau1: float | None = None,
    method: str = "auto",
) -> Calibration:
    """Estimate n, k0, f0, the threshold law and (if rate dependent) t0 from force series.

    Parameters
    ----------
    series : list of ForceSeries
        Force series [N] with known drive speeds [m/s]; several speeds sharpen k_eff and
        allow the decay time to be fitted.
    blocks : int
        Number of contiguous blocks for the batch-means standard errors (>= 4).
    resolution : float
        Force resolution [N]: sample deficits below it count as no failure (noisy data).
    families : tuple of str
        Threshold families to try: ``"exponential"``, ``"uniform"``.
    tau1 : float, optional
        Microscopic time of the decay law [s] (not identifiable apart from t0; default the
        shortest sampling interval, as ``dragcell model`` does).
    method : {"auto", "moments", "coarse"}
        Estimator (see :mod:`spring_model.estimators`).
    """
    if not series:
        raise InputError("calibrate needs at least one force series")
    if any(s.speed is None for s in series):
        raise InputError("calibrate needs the drive speed of every series (give --speed)")
    if blocks < 4:
        raise InputError(f"blocks = {blocks} must be >= 4 for a standard error")
    if method not in ("auto", "moments", "coarse"):
        raise InputError(f"--method {method!r} is not one of auto, moments, coarse")
    fastest = max(series, key=lambda s: s.speed)
    k_eff, k_eff_err, how = _k_eff(series)
    if method == "auto":
        load = k_eff * fastest.speed * fastest.dt
        q = stats(fastest.force, load, max(resolution, 1e-9 * load)).q
        method = "moments" if q < 0.3 else "coarse"
    if method == "coarse":
        per_block = coarse_blocks(fastest, k_eff, blocks)
    else:
        per_block = block_estimates(fastest, k_eff, blocks, resolution, families)
    best = min(per_block["chi2"], key=per_block["chi2"].get)
    est, err = per_block["whole"][best], per_block["err"][best]
    names = ["mean"] if best == "exponential" else ["lower", "upper"]
    n, f0 = est[0], est[1]
    law_params = dict(zip(names, est[2:].tolist(), strict=True))
    notes = {"k_eff_err": how, **per_block.get("notes", {})}
    if not f0 >= 0:
        notes["f0"] = (
            f"the {method} estimate of f0 is {f0:.3g} N < 0 (unconstrained, as estimated; "
            "not clipped): no spring model has it, so Calibration.model refuses it; the "
            "calibration by simulation fits f0 >= 0 as a constraint"
        )
    cal = Calibration(
        n=n,
        n_err=err[0],
        k_eff=k_eff,
        k_eff_err=k_eff_err,
        k0=k_eff / n,
        k0_err=k_eff / n * math.hypot(err[0] / n, k_eff_err / k_eff),
        f0=f0,
        f0_err=err[1],
        law=_spec(best, f0, law_params),
        law_params=law_params,
        law_params_err=dict(zip(names, err[2:].tolist(), strict=True)),
        chi2=per_block["chi2"],
        t0=None,
        t0_err=None,
        tau1=None,
        speeds=sorted(float(s.speed) for s in series),
        method=method,
        notes=notes,
    )
    return fit_decay(cal, series, tau1)


def _k_eff(series: list[ForceSeries]) -> tuple[float, float, str]:
    """Return k_eff [N/m] from the build-up rate peaks, its standard error [N/m], and how.

    Three or more speeds: the standard error of the slope.  One or two, where that fit has
    no residual (it used to report 0.0 for one noisy DEM run): a bootstrap of the build-up
    events of every run.  Batch means would understate it: the rate peak is a mode, whose
    error shrinks more slowly than 1/sqrt(events) (on noisy model runs, blocks gave 0.6 of
    the seed-to-seed scatter, the bootstrap 0.9-1.04).
    """
    speeds = np.array([s.speed for s in series])
    events = [avalanches.find_avalanches(s.force, s.dt, kind="buildup") for s in series]
    peaks = np.array([avalanches.rate_peak(av) for av in events])
    if np.unique(speeds).size >= 3:
        lf = avalanches.k_eff(speeds, peaks)
        return (
            float(lf.slope),
            float(lf.stderr),
            (
                f"standard error of the slope of the build-up rate peaks against v "
                f"({speeds.size} runs)"
            ),
        )
    rng = np.random.default_rng(0)  # a fixed seed: the same files give the same error
    reps = [
        _k_eff_estimate(
            speeds, np.array([avalanches.rate_peak(_resample(av, rng)) for av in events])
        )
        for _ in range(K_EFF_RESAMPLES)
    ]
    return (
        _k_eff_estimate(speeds, peaks),
        float(np.std(reps, ddof=1)),
        (
            f"bootstrap of the build-up events ({K_EFF_RESAMPLES} resamples; a fit at "
            f"{np.unique(speeds).size} speed(s) leaves no residual)"
        ),
    )


def _k_eff_estimate(speeds: np.ndarray, peaks: np.ndarray) -> float:
    """Slope of the peaks [N/s] against speed [m/s], or their mean ratio at one speed."""
    if np.unique(speeds).size >= 2:
        return float(avalanches.k_eff(speeds, peaks).slope)
    return float(np.mean(peaks / speeds))


def _resample(av: avalanches.Avalanches, rng: np.random.Generator) -> avalanches.Avalanches:
    """Draw as many events from ``av`` as it has, with replacement."""
    idx = rng.integers(0, av.count, av.count)
    return replace(
        av,
        **{
            f: getattr(av, f)[idx]
            for f in ("start", "stop", "size", "duration", "rate", "force_start", "force_end")
        },
    )


def _spec(family: str, f0: float, p: dict[str, float]) -> str:
    if family == "exponential":
        # thresholds f0 + Exp(mean); a negative f0 is no offset (Calibration.model refuses it)
        return f"exponential:{p['mean']:.6g}" + (f",{f0:.6g}" if f0 >= 0 else "")
    return f"uniform:{f0 + p['lower']:.6g},{f0 + p['upper']:.6g}"
