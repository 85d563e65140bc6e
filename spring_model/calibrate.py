r"""Calibrating the spring-failure model from force series (DEM, model, or a lab gauge).

This module holds the calibration by estimators, whole: :func:`calibrate` takes k_eff = n k0
from the build-up rate peaks, then n, f0 and the threshold law from one of two estimators
(:func:`block_estimates`, the method of moments on the five statistics of :func:`stats`, for
every threshold family tried; or :func:`coarse_blocks`, from the mean, variance and correlation
length), and the decay time t0 where the runs show a rate dependence (:func:`fit_decay`); the
result is a :class:`Calibration`: n, k_eff, k0, f0, the threshold law and (if rate dependent)
the decay time, with their standard errors in SI units, which builds the calibrated
:class:`~spring_model.model.SpringModel` and writes itself as JSON.  The calibration by
simulation (:mod:`spring_model.simulated`) starts from it.

Uncertainties are batch means: the series is cut into ``blocks`` contiguous pieces, every
estimate is repeated on each, and the standard error is std / sqrt(blocks).  k_eff is the
exception: from three or more speeds, the standard error of its slope; from one or two, a
bootstrap of the build-up events (``notes["k_eff_err"]`` says which).

Estimators (method of moments on the model's exact statistics)
--------------------------------------------------------------
Between failures every spring loads at :math:`k_0 v`, so the build-up rate peak is
:math:`k_{eff} v` with :math:`k_{eff} = n k_0` (:func:`analysis.avalanches.rate_peak`; with
several speeds, the slope of the peaks against v).  With the loading increment per sample
:math:`L = k_{eff} v\,\delta t`, the *deficit* of sample :math:`j`,
:math:`X_j = L - (F_{j+1} - F_j)`, is the summed excess :math:`x = g - f_0` of the failures
in that sample (zero when none failed).  If each spring fails at most once per sample (true
when :math:`\delta t` is short against the loading cycle), spring :math:`i` contributes an
independent Bernoulli(:math:`p`) times an excess, :math:`p = L/(n m_1)`, and

.. math::
    q = P(X > 0) = 1 - (1 - p)^n, \quad
    \kappa_2(X) = n(p m_2 - p^2 m_1^2), \quad
    \kappa_3(X) = n(p m_3 - 3p^2 m_1 m_2 + 2p^3 m_1^3),

with :math:`m_k = E[x^k]`.  Renewal theory adds the force moments
:math:`\langle F \rangle = n f_0 + n m_2/(2 m_1)` and
:math:`\mathrm{Var} F = n\,[m_3/(3 m_1) - m_2^2/(4 m_1^2)]`.  These five statistics are fitted
(weighted least squares, weights from block standard errors) for each threshold family --
exponential excess (unknowns n, mean, f0) and uniform excess (n, lower, upper, f0) -- and the
family with the smaller chi-square per degree of freedom is reported.  ``n`` is the effective
number of springs, a real number.

Coarse-grained estimator (``method="coarse"``)
----------------------------------------------
Sample-to-sample increments of a DEM or lab series are dominated by small fluctuations that
the model does not have, so the deficit statistics above see thousands of tiny "failures".
The coarse estimator uses only statistics at the scale of the correlation length, for an
exponential excess law of mean m: :math:`\mathrm{Var} F = n m^2`,
:math:`\langle F \rangle = n (f_0 + m)`, and :math:`\Delta x_c = c\, m / k_0 = c\, n m / k_{eff}`,
where the pure number :math:`c = \Delta x_c k_0 / m` of the exponential model does not depend
on n (the springs are independent and identical, so the normalised C(t) of the sum is that of
one spring); it is measured once on a long model run with the same t_c estimator.
``method="auto"`` uses the moments when fewer than 30 % of the samples show a deficit (a clean,
finely sampled series) and the coarse estimator otherwise.

Rate extrapolation
------------------
The decay time t0 (modification II) is fitted only when the runs span at least three speeds
and the mean force grows with ln v by more than three standard errors: the calibrated model of
the fastest run is given the decay amplitude A = 1/ln(1 + t0/tau1) that makes the renewal
mean (:func:`spring_model.theory.mean_force`) follow the observed <F>(v); otherwise
:func:`fit_decay` returns the calibration unchanged.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from scipy import optimize

from analysis import avalanches, correlation, fits
from analysis.errors import InputError
from analysis.series import ForceSeries

from . import theory
from .model import SpringModel, simulate
from .thresholds import Exponential, LogDecay, Uniform

#: Bootstrap resamples of the build-up events behind the k_eff error at one or two speeds.
K_EFF_RESAMPLES = 200


@dataclass(frozen=True)
class Calibration:
    """Calibrated model parameters with standard errors (SI units).

    Attributes
    ----------
    n, n_err : float
        Effective number of springs [1].
    k_eff, k_eff_err : float
        Collective stiffness n k0 [N/m].
    k0, k0_err : float
        Stiffness of one spring [N/m].
    f0, f0_err : float
        Reset force [N].
    law : str
        Threshold law as a ``--thresholds`` spec (thresholds g = f0 + excess) [N].
    law_params, law_params_err : dict
        Parameters of the excess law [N].
    chi2 : dict
        Chi-square per degree of freedom of each family tried.
    t0, t0_err : float or None
        Decay time [s] if a rate dependence was found and fitted.
    tau1 : float or None
        The microscopic decay time used [s] (the sampling interval).
    speeds : list of float
        Drive speeds of the runs [m/s].
    method : str
        The estimator used, ``"moments"`` or ``"coarse"``.
    notes : dict of str -> str
        How an uncertainty was had, or why a value is NaN (``None`` in JSON), by field name.
    """

    n: float
    n_err: float
    k_eff: float
    k_eff_err: float
    k0: float
    k0_err: float
    f0: float
    f0_err: float
    law: str
    law_params: dict[str, float]
    law_params_err: dict[str, float]
    chi2: dict[str, float]
    t0: float | None
    t0_err: float | None
    tau1: float | None
    speeds: list[float]
    method: str = "moments"
    notes: dict[str, str] = field(default_factory=dict)

    def model(self, v: float | None = None) -> SpringModel:
        """Build the calibrated model (n rounded to an integer >= 1) at speed ``v`` [m/s].

        Raises
        ------
        InputError
            If f0 < 0: a negative reset force has no spring model.  It is refused, never
            raised to 0 (that changes <F> = n (f0 + m) behind the user's back); the
            calibration by simulation (:mod:`spring_model.simulated`) fits with f0 >= 0 as
            a constraint.
        """
        if not self.f0 >= 0:
            raise InputError(
                f"f0 = {self.f0:.3g} N (+- {self.f0_err:.2g}) from the {self.method} "
                "estimator is < 0 and has no spring model; calibrate by simulation "
                "(dragcell calibrate --by-simulation), which fits f0 >= 0 as a constraint"
            )
        n = max(1, int(round(self.n)))
        p, f0 = self.law_params, self.f0
        if self.law.startswith("exponential"):
            law = Exponential(p["mean"], offset=f0)
        else:
            law = Uniform(f0 + p["lower"], f0 + p["upper"])
        decay = None if self.t0 is None else LogDecay(self.t0, self.tau1)
        return SpringModel(
            n=n, k0=self.k_eff / n, v=v or max(self.speeds), f0=f0, thresholds=law, decay=decay
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary, with the units of every field."""
        out = asdict(self)
        out["units"] = {
            "n": "1",
            "k_eff": "N/m",
            "k0": "N/m",
            "f0": "N",
            "law_params": "N",
            "t0": "s",
            "tau1": "s",
            "speeds": "m/s",
        }
        return out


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
        Estimator (see the module docstring).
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


def fit_decay(cal: Calibration, series: list[ForceSeries], tau1: float | None) -> Calibration:
    """Return ``cal`` with t0 fitted to the mean force against speed, if it grows with ln v."""
    speeds = np.array([s.speed for s in series])
    if np.unique(speeds).size < 3:
        return cal
    means = np.array([s.force.mean() for s in series])
    lf = fits.log_fit(speeds, means)
    if not (lf.b > 3 * lf.b_err and lf.b > 0):
        return cal
    tau1 = float(tau1 if tau1 is not None else min(s.dt for s in series))
    base = cal.model()

    def predict(z: np.ndarray) -> np.ndarray:
        # z = (ln(t0/tau1), ln c): decay time, and a factor c on the undecayed thresholds'
        # excess, since the fastest run only shows thresholds already decayed somewhat
        law = _scaled_law(base, math.exp(z[1]))
        decay = LogDecay(tau1 * math.exp(z[0]), tau1)
        return np.array(
            [
                theory.mean_force(SpringModel(base.n, base.k0, float(v), base.f0, law, decay))
                for v in speeds
            ]
        )

    sol = optimize.least_squares(
        lambda z: predict(z) - means,
        x0=[math.log(1e4), 0.3],
        bounds=([math.log(10.0), -3.0], [math.log(1e15), 3.0]),
    )
    jac = sol.jac
    cov = np.linalg.pinv(jac.T @ jac) * max(np.sum(sol.fun**2) / max(len(means) - 2, 1), 1e-300)
    t0 = tau1 * math.exp(sol.x[0])
    t0_err = t0 * math.sqrt(max(cov[0, 0], 0.0))
    law = _scaled_law(base, math.exp(sol.x[1]))
    return Calibration(
        **{
            **asdict(cal),
            "t0": t0,
            "t0_err": t0_err,
            "tau1": tau1,
            "law": law.spec,
            "law_params": _law_params(law, base.f0),
        }
    )


def _scaled_law(model: SpringModel, c: float):
    law, f0 = model.thresholds, model.f0
    if isinstance(law, Exponential):
        return Exponential(c * law.mean_excess, offset=law.offset)
    return Uniform(f0 + c * (law.g0 - f0), f0 + c * (law.g1 - f0))


def _law_params(law, f0: float) -> dict[str, float]:
    if isinstance(law, Exponential):
        return {"mean": law.mean_excess}
    return {"lower": law.g0 - f0, "upper": law.g1 - f0}


@dataclass(frozen=True)
class _Stats:
    """The five statistics the estimators match, for one piece of series."""

    q: float
    k2: float
    k3: float
    mean: float
    var: float
    load: float  # L = k_eff v dt [N]


def stats(force: np.ndarray, load: float, tol: float) -> _Stats:
    """Return the five statistics of ``force`` [N] at loading increment ``load`` [N]."""
    x = load - np.diff(force)
    x = np.where(x > tol, x, 0.0)
    c = x - x.mean()
    return _Stats(
        q=float(np.mean(x > 0)),
        k2=float(np.mean(c * c)),
        k3=float(np.mean(c**3)),
        mean=float(force.mean()),
        var=float(force.var()),
        load=load,
    )


def _predict(family: str, n: float, f0: float, theta: np.ndarray, load: float) -> np.ndarray:
    if family == "exponential":
        (m,) = theta
        m1, m2, m3 = m, 2 * m * m, 6 * m**3
    else:
        a, b = theta
        m1, m2, m3 = (a + b) / 2, (a * a + a * b + b * b) / 3, (a + b) * (a * a + b * b) / 4
    p = load / (n * m1)
    return np.array(
        [
            1 - (1 - min(p, 1.0)) ** n,
            n * (p * m2 - p * p * m1 * m1),
            n * (p * m3 - 3 * p * p * m1 * m2 + 2 * p**3 * m1**3),
            n * f0 + n * m2 / (2 * m1),
            n * (m3 / (3 * m1) - m2 * m2 / (4 * m1 * m1)),
        ]
    )


def _fit_family(family: str, s: _Stats, scale: np.ndarray) -> tuple[np.ndarray, float]:
    """Weighted least squares of the five statistics; returns (n, f0, theta...) and chi2/dof."""
    obs = np.array([s.q, s.k2, s.k3, s.mean, s.var])
    # start: exponential moments ignoring the O(p) corrections
    m0 = max(s.k2 / (2 * s.load), 1e-12)
    n0 = max(s.var / m0**2, 1.0)
    theta0 = [m0] if family == "exponential" else [0.2 * m0, 1.8 * m0]

    def resid(z):
        n, f0, theta = math.exp(z[0]), z[1], np.exp(z[2:])
        if family == "uniform":
            theta = np.array([theta[0], theta[0] + theta[1]])  # lower, lower + width
        return (_predict(family, n, f0, theta, s.load) - obs) / scale

    z0 = np.r_[
        math.log(n0),
        max(s.mean / n0 - m0, 0.0),
        np.log(theta0 if family == "exponential" else [theta0[0], theta0[1] - theta0[0]]),
    ]
    sol = optimize.least_squares(resid, z0, method="lm", x_scale="jac")
    n, f0, theta = math.exp(sol.x[0]), sol.x[1], np.exp(sol.x[2:])
    if family == "uniform":
        theta = np.array([theta[0], theta[0] + theta[1]])
    dof = max(obs.size - sol.x.size, 1)
    return np.r_[n, f0, theta], float(np.sum(sol.fun**2) / dof)


def block_estimates(
    s: ForceSeries, k_eff: float, blocks: int, resolution: float, families
) -> dict[str, dict]:
    """Method-of-moments estimates per family on the whole series, with batch-means errors."""
    load = k_eff * s.speed * s.dt
    tol = max(resolution, 1e-9 * load)
    pieces = np.array_split(s.force, blocks)
    block_stats = [stats(p, load, tol) for p in pieces]
    scale = np.array(
        [
            np.std([getattr(b, k) for b in block_stats], ddof=1)
            for k in ("q", "k2", "k3", "mean", "var")
        ]
    ) / math.sqrt(blocks)
    scale = np.where(scale > 0, scale, 1e-12)
    whole = stats(s.force, load, tol)
    out: dict[str, dict] = {"whole": {}, "err": {}, "chi2": {}}
    for fam in families:
        est, chi2 = _fit_family(fam, whole, scale)
        reps = np.array([_fit_family(fam, b, scale * math.sqrt(blocks))[0] for b in block_stats])
        out["whole"][fam] = est
        out["err"][fam] = reps.std(axis=0, ddof=1) / math.sqrt(blocks)
        out["chi2"][fam] = chi2
    return out


@functools.lru_cache(maxsize=1)
def _coarse_constant() -> float:
    """Measure c = dx_c k0 / m of the exponential-threshold model once (about 1e5 cycles).

    Deterministic (fixed seed); its own statistical error is about 1 %.
    """
    model = SpringModel(n=4, k0=1.0, v=1.0, thresholds=Exponential(1.0))
    run = simulate(model, duration=2.5e4, sample_dt=0.02, seed=12345)
    corr = correlation.autocorrelation(run.series.force, run.series.dt, max_lag=2000)
    return float(correlation.correlation_time(corr).t_c)  # v = k0 = m = 1


def _coarse(force: np.ndarray, dt: float, speed: float, k_eff: float) -> np.ndarray:
    corr = correlation.autocorrelation(force, dt, max_lag=min(force.size // 2, 200000))
    dxc = correlation.correlation_time(corr).t_c * speed
    std, mean = force.std(), force.mean()
    n = (dxc * k_eff / (_coarse_constant() * std)) ** 2
    m = std / math.sqrt(n)
    return np.array([n, mean / n - m, m])


def coarse_blocks(s: ForceSeries, k_eff: float, blocks: int) -> dict[str, dict]:
    """Coarse-grained estimate (exponential excess) on the whole series, with batch-means errors."""
    whole = _coarse(s.force, s.dt, s.speed, k_eff)
    reps = np.array([_coarse(p, s.dt, s.speed, k_eff) for p in np.array_split(s.force, blocks)])
    err = reps.std(axis=0, ddof=1) / math.sqrt(blocks)
    return {
        "whole": {"exponential": whole},
        "err": {"exponential": err},
        "chi2": {"exponential": float("nan")},
        "notes": {
            "chi2": "the coarse estimator solves three statistics for three "
            "parameters: no residual is left for a chi-square"
        },
    }
