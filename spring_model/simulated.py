r"""Calibration by simulation: the model fitted to the pipeline's own summaries of a series.

:func:`calibrate_by_simulation` fits the exponential-threshold model (modification I: n, k_eff =
n k0, the mean threshold excess m and the reset force f0) so that the model, read through the
same gauge and sampled like the observed series (same speed and interval), has the same
*summaries* (:func:`summaries`): <F>, std(F), quantiles of F/<F>, the variance-normalised
spectrum in log bins, release rate, sizes and durations, and the correlation length dx_c.

The result is a :class:`SimulatedCalibration`: each parameter (a :class:`Parameter`) with its
standard error and 95 % interval, their correlations and the pairs that trade off, the
per-summary misfit at the best fit, the profile over n; it builds the calibrated model, converts
to the fields of :class:`~spring_model.calibrate.Calibration`, and writes itself as JSON.

Method (the method of simulated moments, or indirect inference)
----------------------------------------------------------------
* Start: the moment estimator (:func:`spring_model.calibrate.calibrate`), with a negative f0
  started at 0 and n rounded.
* Objective: :math:`Q(\theta) = \sum_i [(\bar s_i(\theta) - \bar s_i^{obs})/\sigma_i]^2`, with
  :math:`\bar s^{obs}` the mean summaries of the K observed series, :math:`\bar s(\theta)`
  those of R model series of each observed length, and :math:`\sigma_i` the one-series scatter
  of summary i, measured once on model series at the start (so Q is one fixed function).
  Every evaluation uses the same seeds (common random numbers): the thresholds are drawn by
  inverse CDF from fixed uniforms, so Q varies smoothly with the continuous parameters.
* Optimiser: :func:`scipy.optimize.minimize` Nelder-Mead on (ln k_eff, ln m, f0/m_start) with
  the bound f0 >= 0 -- a constraint of the estimator, never a clip; the notes say when it is
  active.  Nelder-Mead because the simulated Q is piecewise smooth (an event crossing a sample
  boundary moves a summary by a step), where gradient methods stall; a simulation-based
  inference library (sbi, ELFI) would need thousands of simulations per posterior and a
  trained density estimator -- more than a four-parameter fit with exact, cheap simulations
  needs.
* n is an integer: Q is profiled over n (each n its own continuous fit) on a geometric grid
  around the start, then by integer golden-section search to the best n.
* Intervals: the sandwich covariance of the minimum-distance estimator,
  :math:`(J^T W J)^{-1} J^T W \Sigma W J (J^T W J)^{-1}`, :math:`W = \mathrm{diag}(\sigma^{-2})`,
  J the finite-difference Jacobian of the summaries (common random numbers; n by n +- a step,
  a local continuous relaxation that is fair for n >~ 3), and
  :math:`\Sigma = \Sigma_1 (1/K + 1/(RK))` the covariance of observed minus simulated summaries
  from fresh model series at the best fit.  n's 95 % interval is +-1.96 standard errors rounded
  outward.  The continuous parameters trade off along n (one n more moves k_eff by several of
  its standard errors at fixed n), and Nelder-Mead stops anywhere along the flat valley that
  leaves (a tighter tolerance moves k_eff by more than its sandwich error at the same Q), so
  a +-1.96 sandwich interval at the chosen n covers the truth far less often than 95 %.
  Each of k_eff, m and f0 therefore gets the *union* of its conditional 95 % intervals over
  the n in n's 95 % interval: the fit at each such n (done while profiling, or fitted for it)
  +-1.96 standard errors of the sandwich at fixed n (in ln for k_eff and m; f0's cut at 0).
  It covers whenever n's interval holds the true n and the true n's conditional interval
  holds the parameter, and the spread of the fits over n also carries the optimiser's.  The
  standard error reported is the one the interval's width implies (half-width / 1.96, in ln
  for k_eff and m).  Correlations are the sandwich's, and pairs whose estimates correlate
  beyond :data:`TRADE_OFF` are reported as trading off.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize, stats

from analysis.errors import InputError, require
from analysis.gauge import Gauge
from analysis.series import ForceSeries
from analysis.summaries import SUMMARY_NAMES, spectrum_edges, summaries

from .calibrate import Calibration, calibrate
from .model import SpringModel, simulate
from .thresholds import Exponential, LogDecay, ScipyLaw, ThresholdLaw, Uniform

#: Parameters fitted.
PARAMETERS = ("n", "k_eff", "mean_excess", "f0")
#: |correlation| of two estimates above which they are said to trade off.
TRADE_OFF = 0.7
#: Relative standard error a long enough series reaches on n, k_eff and m [1].
TARGET_PRECISION = 0.10
#: Doublings (or halvings) of n tried beyond the start's bracket [2, n/2] before n is
#: reported as not bracketed (Q still falling at the edge of the search).
WIDEN = 3
#: Value of Q for parameters whose series lacks a summary (no release, undetermined t_c).
MISSING = 1e12
#: Most continuous fits the intervals are joined over (n's 95 % set is thinned beyond it).
MAX_N_FITS = 12
#: Threshold families a calibration can fit, each parametrised by its mean excess m above f0.
LAWS = ("exponential", "uniform", "gamma")


@dataclass(frozen=True)
class Variant:
    """The model class a calibration fits: the threshold family and the decay, held fixed.

    The fit's parameters are always n, k_eff, the mean threshold excess m above f0, and f0;
    a variant fixes the shape of the thresholds around them and whether they decay, so that
    the model classes the paper names (Sec. IV) are fitted alike and compared by their best Q.

    Parameters
    ----------
    law : {"exponential", "uniform", "gamma"}
        ``exponential``: g = f0 + Exp(mean m) (modification I, the default).  ``uniform``:
        g uniform on [f0, f0 + 2 m], the widest band of the original model that starts at the
        reset force.  ``gamma``: g - f0 gamma-distributed with mean m and shape ``shape``
        (shape 1 is the exponential; below 1 heavier tails, above 1 narrower).
    shape : float
        Shape of the ``gamma`` law [1] (> 0); must be 1 for the other laws.
    t0_samples : float or None
        Threshold decay (modification II, :class:`~spring_model.thresholds.LogDecay`,
        multiplicative, tau1 one sampling interval) with t0 this many sampling intervals (the
        paper: ~10^5 time steps); ``None``: no decay.
    absence : float
        Chains removed and added: a failed chain stays absent for a mean time ``absence``
        times its mean loading time m/(k0 v) before a new one forms at f0
        (:attr:`~spring_model.model.SpringModel.reform_length` = absence m / k0), so a
        fraction absence/(1 + absence) of the chains is missing on average; 0, the paper's
        model, re-forms it at once.
    """

    law: str = "exponential"
    shape: float = 1.0
    t0_samples: float | None = None
    absence: float = 0.0

    def __post_init__(self) -> None:
        require(self.law in LAWS, f"variant law = {self.law!r} must be one of {', '.join(LAWS)}")
        require(
            math.isfinite(self.shape) and self.shape > 0,
            f"variant shape = {self.shape} must be > 0",
        )
        require(
            self.law == "gamma" or self.shape == 1.0,
            f"variant shape = {self.shape} applies to the gamma law only (give 1)",
        )
        require(
            self.t0_samples is None or (math.isfinite(self.t0_samples) and self.t0_samples > 1),
            f"variant t0_samples = {self.t0_samples} must be > 1 (sampling intervals)",
        )
        require(
            math.isfinite(self.absence) and self.absence >= 0,
            f"variant absence = {self.absence} must be >= 0 (mean loading times)",
        )

    @property
    def label(self) -> str:
        """Short name, e.g. ``exponential``, ``gamma k=0.5``, ``exponential, t0=1e5 dt``."""
        text = self.law + (f" k={self.shape:g}" if self.law == "gamma" else "")
        text += "" if self.t0_samples is None else f", t0={self.t0_samples:g} dt"
        return text + (f", absent {self.absence:g} cycles" if self.absence else "")

    def thresholds(self, m: float, f0: float) -> ThresholdLaw:
        """Return the threshold law of mean excess ``m`` [N] above ``f0`` [N]."""
        if self.law == "uniform":
            return Uniform(f0, f0 + 2 * m)
        if self.law == "gamma" and self.shape != 1.0:
            k = self.shape
            return ScipyLaw(stats.gamma(k, loc=f0, scale=m / k), label=f"gamma:{k:g},{m:g},{f0:g}")
        return Exponential(m, offset=f0)

    def model(self, n: int, k_eff: float, m: float, f0: float, v: float, dt: float) -> SpringModel:
        """Return the model of this class at n, k_eff [N/m], m [N], f0 [N], speed v, sample dt."""
        decay = None if self.t0_samples is None else LogDecay(self.t0_samples * dt, dt)
        k0 = k_eff / n
        return SpringModel(
            n=int(n),
            k0=k0,
            v=v,
            f0=f0,
            thresholds=self.thresholds(m, f0),
            decay=decay,
            reform_length=self.absence * m / k0,
        )

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "law": self.law,
            "shape": self.shape,
            "t0_samples": self.t0_samples,
            "absence": self.absence,
        }


@dataclass(frozen=True)
class Parameter:
    """One fitted parameter: value, standard error and 95 % interval (SI units)."""

    value: float
    stderr: float
    interval: tuple[float, float]


@dataclass(frozen=True)
class SimulatedCalibration:
    """The model calibrated by simulation (SI units).

    Attributes
    ----------
    parameters : dict of str -> Parameter
        ``n`` [1], ``k_eff`` [N/m], ``mean_excess`` (m) [N], ``f0`` [N].
    correlation : (4, 4) ndarray
        Correlation of the estimates, in the order of :data:`PARAMETERS`.
    trade_offs : list of (str, str, float)
        Pairs whose estimates correlate beyond :data:`TRADE_OFF`.
    objective : float
        Q at the best fit [1] (~ number of summaries for a model that fits).
    z_scores : dict of str -> float
        Per summary, (model - observed) / its standard error at the best fit: which
        statistic fails, and by how much.
    observed, simulated, scatter : (d,) ndarray
        Mean observed and simulated summaries, and the one-series scatter sigma.
    profile : dict of int -> float
        Q minimised at each n tried.
    along_n : dict of int -> (float, float, float)
        The continuous fit (k_eff [N/m], m [N], f0 [N]) at each n of n's 95 % interval (every
        integer of it, thinned to :data:`MAX_N_FITS` when n is poorly known): the trade-off
        along n, and what the intervals of k_eff, m and f0 join.
    start : Calibration
        The moment calibration the fit started from.
    gauge : dict or None
        The gauge the model was read through.
    evaluations : int
        Model simulations (of R K series each) the fit made.
    notes : dict of str -> str
        What was done: constraint activity, the warning of a too-short series, seeds.
    variant : Variant
        The model class fitted (threshold family and decay).
    dt : float
        Sampling interval of the fitted series [s] (the decay's time unit).
    """

    parameters: dict[str, Parameter]
    correlation: np.ndarray
    trade_offs: list[tuple[str, str, float]]
    objective: float
    z_scores: dict[str, float]
    observed: np.ndarray
    simulated: np.ndarray
    scatter: np.ndarray
    profile: dict[int, float]
    along_n: dict[int, tuple[float, float, float]]
    start: Calibration
    gauge: dict[str, float] | None
    evaluations: int
    notes: dict[str, str] = field(default_factory=dict)
    variant: Variant = field(default_factory=Variant)
    dt: float = math.nan

    def model(self, v: float) -> SpringModel:
        """Build the calibrated model at speed ``v`` [m/s] (f0 >= 0 by construction)."""
        p = {k: q.value for k, q in self.parameters.items()}
        return self.variant.model(int(p["n"]), p["k_eff"], p["mean_excess"], p["f0"], v, self.dt)

    def to_calibration(self) -> Calibration:
        """Return the result in the fields of :class:`Calibration` (method ``"simulation"``)."""
        p = self.parameters
        n, k_eff = p["n"], p["k_eff"]
        k0 = k_eff.value / n.value
        return Calibration(
            n=n.value,
            n_err=n.stderr,
            k_eff=k_eff.value,
            k_eff_err=k_eff.stderr,
            k0=k0,
            k0_err=k0 * math.hypot(n.stderr / n.value, k_eff.stderr / k_eff.value),
            f0=p["f0"].value,
            f0_err=p["f0"].stderr,
            law=self.variant.thresholds(p["mean_excess"].value, p["f0"].value).spec,
            law_params={"mean": p["mean_excess"].value},
            law_params_err={"mean": p["mean_excess"].stderr},
            chi2={self.variant.law: self.objective / max(len(self.observed) - 4, 1)},
            t0=None,
            t0_err=None,
            tau1=None,
            speeds=self.start.speeds,
            method="simulation",
            notes=self.notes,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the :class:`Calibration` fields plus a ``simulation`` block."""
        out = self.to_calibration().to_dict()
        out["simulation"] = {
            "parameters": {
                k: {"value": q.value, "stderr": q.stderr, "interval_95": list(q.interval)}
                for k, q in self.parameters.items()
            },
            "correlation": {
                "order": list(PARAMETERS),
                "matrix": self.correlation.tolist(),
            },
            "trade_offs": [list(t) for t in self.trade_offs],
            "objective": self.objective,
            "z_scores": self.z_scores,
            "summaries": {
                name: {"observed": o, "model": s, "scatter": d}
                for name, o, s, d in zip(
                    SUMMARY_NAMES, self.observed, self.simulated, self.scatter, strict=True
                )
            },
            "profile_n": {str(k): v for k, v in sorted(self.profile.items())},
            "along_n": {
                str(n): dict(zip(PARAMETERS[1:], v, strict=True))
                for n, v in sorted(self.along_n.items())
            },
            "start": {"method": self.start.method, "n": self.start.n, "f0": self.start.f0},
            "gauge": self.gauge,
            "evaluations": self.evaluations,
            "variant": self.variant.as_dict(),
            "units": {"k_eff": "N/m", "mean_excess": "N", "f0": "N", "n": "1"},
        }
        return out


class _Simulator:
    """Summaries of the model read like the observed series, with fixed seeds."""

    def __init__(
        self, observed: list[ForceSeries], gauge: Gauge | None, reps: int, variant: Variant
    ):
        self.lengths = [s.force.size for s in observed]
        self.dt, self.speed = observed[0].dt, float(observed[0].speed)
        self.edges = spectrum_edges(observed[0])
        self.gauge, self.reps, self.variant = gauge, reps, variant
        self.calls = 0

    def model(self, n: int, k_eff: float, m: float, f0: float) -> SpringModel:
        return self.variant.model(n, k_eff, m, f0, self.speed, self.dt)

    def chunks(self, params: tuple, seed: int, reps: int | None = None) -> np.ndarray:
        """(reps * K, d) summaries of ``reps`` model series of each observed length."""
        reps = reps or self.reps
        sizes = self.lengths * reps
        run = simulate(
            self.model(*params),
            duration=(sum(sizes) - 1) * self.dt,
            sample_dt=self.dt,
            seed=seed,
            gauge=self.gauge,
        )
        self.calls += 1
        cuts = np.cumsum(sizes)[:-1]
        return np.array(
            [
                summaries(f, self.dt, self.speed, self.edges)
                for f in np.split(run.series.force, cuts)
            ]
        )


def calibrate_by_simulation(
    series: list[ForceSeries],
    *,
    gauge: Gauge | None = None,
    reps: int = 2,
    seed: int = 0,
    start: Calibration | None = None,
    max_evaluations: int = 90,
    variant: Variant | None = None,
    exclude: tuple[str, ...] = (),
) -> SimulatedCalibration:
    """Fit n, k_eff, the mean threshold excess m and f0 >= 0 by matching simulated summaries.

    Parameters
    ----------
    series : list of ForceSeries
        The observed series [N] (e.g. replicas of one DEM condition): one drive speed [m/s]
        and one sampling interval [s].
    gauge : analysis.gauge.Gauge, optional
        The gauge the observed series were read through (a DEM run's:
        ``Gauge.from_parameters``); the model is read through it.  ``None``: the bare sum.
    reps : int
        Model series simulated per observed series in each evaluation (R).
    seed : int
        Root seed of the common random numbers (every evaluation uses the same ones).
    start : Calibration, optional
        Starting point (default: :func:`spring_model.calibrate.calibrate` on ``series``).
    max_evaluations : int
        Nelder-Mead evaluations per value of n.
    variant : Variant, optional
        The model class (threshold family, decay); default the exponential thresholds of
        modification I without decay.
    exclude : tuple of str
        Summaries (names of :data:`~analysis.summaries.SUMMARY_NAMES`) left out of Q, e.g. one
        the model class cannot reproduce, so that it does not pull the others; their z-scores
        at the best fit are still reported.

    Returns
    -------
    SimulatedCalibration
        n with its sandwich interval; k_eff, m and f0 with the union of their intervals at
        fixed n over the n of n's interval (module docstring).  Warns (``RuntimeWarning``,
        and says it in ``notes["length"]``) when the series are too short for 10 % on n,
        k_eff and m, with how much more drive would do.
    """
    require(bool(series), "calibration by simulation needs at least one force series")
    require(reps >= 1, f"reps = {reps} must be >= 1")
    for s in series:
        require(s.speed is not None, "calibration by simulation needs the drive speed (--speed)")
        require(
            abs(s.dt / series[0].dt - 1) < 1e-6 and abs(s.speed / series[0].speed - 1) < 1e-6,
            "calibration by simulation needs one drive speed and one sampling interval; "
            f"got dt {s.dt:g} s, v {s.speed:g} m/s against {series[0].dt:g}, {series[0].speed:g}",
        )
    for name in exclude:
        require(
            name in SUMMARY_NAMES,
            f"exclude: {name!r} is not a summary (one of {', '.join(SUMMARY_NAMES)})",
        )
    start = start or calibrate(series)
    variant = variant or Variant()
    sim = _Simulator(series, gauge, reps, variant)
    obs_each = np.array([summaries(s.force, s.dt, sim.speed, sim.edges) for s in series])
    observed = obs_each.mean(axis=0)
    k_s, m_s = start.k_eff, start.law_params.get("mean", math.nan)
    if not (math.isfinite(k_s) and k_s > 0 and math.isfinite(m_s) and m_s > 0):
        raise InputError(
            f"the moment calibration gives k_eff = {k_s:.3g} N/m, m = {m_s:.3g} N: no start "
            "for the calibration by simulation (both must be > 0)"
        )
    n_s = max(1, int(round(start.n))) if math.isfinite(start.n) else 1
    f0_s = max(start.f0, 0.0) if math.isfinite(start.f0) else 0.0

    def natural(n: int, x: np.ndarray) -> tuple:
        return (n, k_s * math.exp(x[0]), m_s * math.exp(x[1]), m_s * max(x[2], 0.0))

    x_start = np.array([0.0, 0.0, f0_s / m_s])
    scatter_chunks = sim.chunks(natural(n_s, x_start), seed + 7919, max(1, 24 // len(series)))
    scatter = np.std(scatter_chunks, axis=0, ddof=1)
    valid = np.isfinite(observed) & np.isfinite(scatter) & (scatter > 0)
    use = valid & ~np.isin(SUMMARY_NAMES, exclude)
    notes = {
        "method": "method of simulated moments: Nelder-Mead on (ln k_eff, ln m, f0/m) with "
        "f0 >= 0 a bound, n profiled; sandwich intervals, those of k_eff, m and f0 the union "
        "of their intervals at fixed n over the n in n's 95 % interval",
        "seeds": f"common random numbers: seed {seed} for every evaluation ({reps} model "
        f"series per observed one); scatter from seed {seed + 7919}, covariance from "
        f"seed {seed + 104729}",
    }
    if not valid.all():
        notes["summaries"] = "not matched (undetermined in the data or the model): " + ", ".join(
            n for n, u in zip(SUMMARY_NAMES, valid, strict=True) if not u
        )
    if exclude:
        notes["excluded"] = "left out of Q by request: " + ", ".join(exclude)

    def q_of(params: tuple) -> float:
        s = sim.chunks(params, seed).mean(axis=0)[use]
        r = (s - observed[use]) / scatter[use]
        return float(r @ r) if np.isfinite(r).all() else MISSING

    fits: dict[int, tuple[float, np.ndarray]] = {}

    def minimise(n: int, x0: np.ndarray, step: float, evaluations: int):
        return optimize.minimize(
            lambda x: q_of(natural(n, x)),
            x0,
            method="Nelder-Mead",
            bounds=[(-5, 5), (-7, 7), (0, 50)],
            options={
                "maxfev": evaluations,
                "xatol": 1e-3,
                "fatol": 1e-2,
                "initial_simplex": x0 + np.vstack([np.zeros(3), step * np.eye(3)]),
            },
        )

    def fit_n(n: int) -> float:
        if n not in fits:
            near = min(fits, key=lambda k: abs(math.log(k / n)), default=None)
            x0 = x_start.copy() if near is None else fits[near][1].copy()
            if near is not None:
                x0[1] += 0.5 * math.log(near / n)  # std ~ sqrt(n) m: keep it
            sol = minimise(n, x0, 0.15, max_evaluations)
            fits[n] = (float(sol.fun), sol.x)
        return fits[n][0]

    best_n = _profile_n(fit_n, n_s)
    # the profile's fits stop at max_evaluations; the chosen n is polished to convergence
    polish = minimise(best_n, fits[best_n][1], 0.03, 3 * max_evaluations)
    if polish.fun < fits[best_n][0]:
        fits[best_n] = (float(polish.fun), polish.x)
    if best_n > 1 and best_n in (min(fits), max(fits)):
        notes["n"] = (
            f"not bracketed: Q still falls at n = {best_n}, the edge of the search "
            f"({min(fits)} .. {max(fits)}); n is at best a bound, its interval not meaningful"
        )
    x_best = fits[best_n][1]
    params = natural(best_n, x_best)
    cov_chunks = sim.chunks(params, seed + 104729, max(1, 32 // len(series)))
    jac = _jacobian(sim, params, x_best, m_s, seed, use, scatter)
    sigma = np.cov(cov_chunks[:, use] / scatter[use], rowvar=False)
    cov, conditional = _sandwich(jac, sigma * (1 / len(series) + 1 / (reps * len(series))))
    n_param = _n_parameter(best_n, math.sqrt(max(cov[0, 0], 0.0)))
    n_set = _n_set(n_param.interval, fits)
    for n in n_set:
        fit_n(n)  # most were fitted while profiling; the rest cost one fit each
    better = [n for n in n_set if fits[n][0] < fits[best_n][0]]
    if better:
        notes["n_set"] = (
            f"n = {', '.join(map(str, better))} (fitted for the intervals) reach a lower Q than "
            f"the chosen n = {best_n}: the profile over n is flat or noisy there"
        )
    along_n = {n: natural(n, fits[n][1])[1:] for n in n_set}
    parameters = {"n": n_param, **_union_intervals(along_n, params, conditional, m_s)}
    corr, trade = _correlation(cov)
    simulated = sim.chunks(params, seed).mean(axis=0)
    z = (simulated - observed) / (scatter * math.sqrt(1 / len(series) + 1 / (reps * len(series))))
    if params[3] <= 1e-9 * m_s:
        notes["f0"] = (
            "the bound f0 >= 0 is active at the best fit: the data want f0 <= 0 (the moment "
            f"estimate was {start.f0:.3g} N); f0 = 0 is the constrained optimum, its interval "
            "one-sided"
        )
    _length_note(notes, parameters, series)
    return SimulatedCalibration(
        parameters=parameters,
        correlation=corr,
        trade_offs=trade,
        objective=fits[best_n][0],
        z_scores={k: float(v) for k, v, u in zip(SUMMARY_NAMES, z, valid, strict=True) if u},
        observed=observed,
        simulated=simulated,
        scatter=scatter,
        profile={k: v[0] for k, v in fits.items()},
        along_n=along_n,
        start=start,
        gauge=None if gauge is None else gauge.as_dict(),
        evaluations=sim.calls,
        notes=notes,
        variant=variant,
        dt=sim.dt,
    )


def _profile_n(fit_n, n_start: int) -> int:
    """Integer n minimising the profiled Q: a geometric bracket, then golden-section search."""
    grid = sorted({max(1, round(n_start * f)) for f in (0.5, 1.0, 2.0)})
    for n in grid:
        fit_n(n)
    for _ in range(WIDEN):  # widen until the best is inside the bracket (or at n = 1)
        best = min(grid, key=fit_n)
        if best == grid[-1]:
            grid.append(2 * best)
        elif best == grid[0] and best > 1:
            grid.insert(0, max(1, best // 2))
        else:
            break
        fit_n(grid[-1] if best == grid[-2] else grid[0])
    best = min(grid, key=fit_n)
    if best in (grid[0], grid[-1]) and best > 1:
        return best  # still at the edge: the caller notes that n is not bracketed
    i = grid.index(best)
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    while hi - lo > 2:
        a, b = lo + (hi - lo) // 3, hi - (hi - lo) // 3
        if fit_n(a) <= fit_n(b):
            hi = b
        else:
            lo = a
    return min(range(lo, hi + 1), key=fit_n)


def _jacobian(sim, params, x, m_s, seed, use, scatter) -> np.ndarray:
    """Finite-difference Jacobian of the scaled summaries in (n, ln k_eff, ln m, f0/m_start)."""
    n = params[0]
    dn = max(1, round(0.1 * n))

    def summ(nn, xx):
        return sim.chunks((nn, *_natural_tail(xx, params, x, m_s)), seed).mean(axis=0)[use]

    cols = [(summ(n + dn, x) - summ(max(1, n - dn), x)) / (n + dn - max(1, n - dn))]
    for j in range(3):
        h = np.zeros(3)
        h[j] = 0.05
        if j == 2 and x[2] < 0.05:  # at the bound: forward difference
            cols.append((summ(n, x + h) - summ(n, x)) / 0.05)
        else:
            cols.append((summ(n, x + h) - summ(n, x - h)) / 0.1)
    return np.column_stack(cols) / scatter[use][:, None]


def _sandwich(jac: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sandwich covariance of all four estimates, and of the continuous three at fixed n."""

    def of(j):
        bread = np.linalg.pinv(j.T @ j)
        return bread @ j.T @ sigma @ j @ bread

    return of(jac), of(jac[:, 1:])


def _n_parameter(n: int, se: float) -> Parameter:
    """Return n with its 95 % interval: +-1.96 standard errors rounded outward, n >= 1."""
    return Parameter(
        float(n), float(se), (max(1.0, math.floor(n - 1.96 * se)), math.ceil(n + 1.96 * se))
    )


def _n_set(interval: tuple[float, float], fits: dict) -> tuple[int, ...]:
    """Return the n the continuous intervals are joined over: n's 95 % interval (thinned)."""
    lo, hi = int(interval[0]), int(interval[1])
    if hi - lo < MAX_N_FITS:
        return tuple(range(lo, hi + 1))
    # an n this poorly known: a geometric grid across its interval, plus the n already fitted
    grid = {round(v) for v in np.geomspace(lo, hi, MAX_N_FITS)}
    return tuple(sorted(grid | {n for n in fits if lo <= n <= hi}))


def _union_intervals(along_n: dict, params: tuple, conditional: np.ndarray, m_s: float) -> dict:
    """Return k_eff, m and f0, each with the union of its 95 % intervals at fixed n over n.

    ``along_n`` maps each n of n's 95 % set to the continuous fit (k_eff, m, f0) at that n;
    ``conditional`` is the sandwich covariance of (ln k_eff, ln m, f0/m_start) at fixed n.
    The standard error given is the one the interval's width implies (half-width / 1.96, in
    ln for k_eff and m; f0's before the cut at 0).
    """
    se = np.sqrt(np.maximum(np.diag(conditional), 0.0))
    out = {}
    for j, name in enumerate(PARAMETERS[1:]):
        values = np.array([p[j] for p in along_n.values()])
        if j < 2:  # k_eff and m: in ln
            lo, hi = values.min() * math.exp(-1.96 * se[j]), values.max() * math.exp(1.96 * se[j])
            stderr = params[1 + j] * math.log(hi / lo) / (2 * 1.96)
        else:  # f0, in units of m_start; cut at the bound
            lo, hi = values.min() - 1.96 * m_s * se[j], values.max() + 1.96 * m_s * se[j]
            stderr = (hi - lo) / (2 * 1.96)
        out[name] = Parameter(params[1 + j], float(stderr), (max(float(lo), 0.0), float(hi)))
    return out


def _correlation(cov: np.ndarray) -> tuple[np.ndarray, list[tuple[str, str, float]]]:
    """Correlation of the four estimates (sandwich) and the pairs beyond :data:`TRADE_OFF`."""
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    corr = cov / np.outer(se, se) if np.all(se > 0) else np.full_like(cov, np.nan)
    trade = [
        (PARAMETERS[i], PARAMETERS[j], float(corr[i, j]))
        for i in range(4)
        for j in range(i + 1, 4)
        if abs(corr[i, j]) > TRADE_OFF
    ]
    return corr, trade


def _natural_tail(xx, params, x, m_s) -> tuple:
    """(k_eff, m, f0) at transformed ``xx``, relative to the best fit ``params`` at ``x``."""
    _, k_eff, m, _ = params
    return (
        k_eff * math.exp(xx[0] - x[0]),
        m * math.exp(xx[1] - x[1]),
        m_s * max(xx[2], 0.0),
    )


def _length_note(notes: dict, parameters: dict[str, Parameter], series: list[ForceSeries]):
    """Warn, and note, when n, k_eff or m is known to worse than ``TARGET_PRECISION``."""
    rel = {k: parameters[k].stderr / parameters[k].value for k in ("n", "k_eff", "mean_excess")}
    worst = max(rel, key=rel.get)
    if not rel[worst] > TARGET_PRECISION:
        return
    factor = (rel[worst] / TARGET_PRECISION) ** 2
    drive = sum(s.duration * s.speed for s in series)
    text = (
        f"too short: {worst} is known to {100 * rel[worst]:.0f} % (standard error); about "
        f"{factor:.2g}x more drive ({factor * drive:.3g} m over the {len(series)} series, now "
        f"{drive:.3g} m) would bring n, k_eff and m to {100 * TARGET_PRECISION:.0f} %"
    )
    notes["length"] = text
    warnings.warn(text, RuntimeWarning, stacklevel=3)


def simulate_like(
    fit: SimulatedCalibration,
    series: list[ForceSeries],
    *,
    gauge: Gauge | None = None,
    seed: int = 1,
) -> list[ForceSeries]:
    """One model series per observed one: its length, speed and interval, through ``gauge``.

    Seeds ``seed``, ``seed + 1``, ... (pass ones the fit did not use, so these series are new
    draws, as another replica of the condition would be).
    """
    return [
        simulate(
            fit.model(float(s.speed)),
            duration=s.duration,
            sample_dt=s.dt,
            seed=seed + i,
            gauge=gauge,
        ).series
        for i, s in enumerate(series)
    ]
