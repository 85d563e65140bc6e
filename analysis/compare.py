"""Distances between two force series on the shared pipeline (e.g. DEM against the model).

Every distance compares *shapes* in the units where the paper's collapses hold: forces over
their mean, spectra against displacement (f/v, v P), avalanche sizes and durations over their
means; the time scales are compared as ratios.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import ks_2samp

from . import avalanches, correlation, spectra, stats
from .errors import InputError, require
from .series import ForceSeries


@dataclass(frozen=True)
class Comparison:
    """Distances between series ``a`` and ``b`` (all dimensionless).

    Attributes
    ----------
    ks_force : float
        KS distance between F/<F> of the two series.
    log_spectral_distance : float
        RMS over log-spaced f/v of log10 of the ratio of the rate-collapsed spectra v P
        [decades], after each is normalised by its variance (shape only).
    ks_avalanche_size, ks_avalanche_duration : float
        KS distances of release sizes / durations, each scaled by its mean.
    t_c_ratio : float
        t_c(a) / t_c(b).
    dx_c_ratio : float or None
        dx_c(a) / dx_c(b), if both speeds are known.
    """

    ks_force: float
    log_spectral_distance: float
    ks_avalanche_size: float
    ks_avalanche_duration: float
    t_c_ratio: float
    dx_c_ratio: float | None


def log_spectral_distance(a: ForceSeries, b: ForceSeries, *, points: int = 30) -> float:
    """RMS log10 distance of two spectra in displacement units, normalised by variance [dec].

    Both spectra are collapsed by speed (x = f/v [1/m], y = v P / Var F [m]), averaged in
    ``points`` logarithmic bins of x inside the range both cover (below each Nyquist/4), and
    compared bin by bin.  Averaging within bins keeps the Welch scatter of the many
    high-frequency points from dominating the distance.
    """
    if a.speed is None or b.speed is None:
        raise InputError("the spectral distance needs both drive speeds (use --speed)")
    curves = []
    for s in (a, b):
        spec = spectra.power_spectrum(s.force, s.dt)
        x, y = spectra.collapse_by_rate(spec, s.speed)
        keep = (x > 0) & (spec.freq <= 0.25 / (2 * s.dt))
        curves.append((x[keep], y[keep] / s.force.var()))
    lo = max(c[0][0] for c in curves)
    hi = min(c[0][-1] for c in curves)
    if not hi > 2 * lo:
        raise InputError("the two spectra overlap over less than a factor 2 in f/v")
    edges = np.geomspace(lo, hi * (1 + 1e-12), points + 1)
    binned = []
    for x, y in curves:
        idx = np.digitize(x, edges) - 1
        ok = (idx >= 0) & (idx < points)
        total = np.bincount(idx[ok], weights=y[ok], minlength=points)
        count = np.bincount(idx[ok], minlength=points)
        binned.append((total, count))
    both = (binned[0][1] > 0) & (binned[1][1] > 0)
    ratio = [t[both] / c[both] for t, c in binned]
    return float(np.sqrt(np.mean(np.log10(ratio[0] / ratio[1]) ** 2)))


def compare(a: ForceSeries, b: ForceSeries) -> Comparison:
    """All distances of :class:`Comparison` between series ``a`` and ``b``."""
    av = [avalanches.find_avalanches(s.force, s.dt, kind="release") for s in (a, b)]
    tc = [
        correlation.correlation_time(correlation.autocorrelation(s.force, s.dt)).t_c for s in (a, b)
    ]
    known = a.speed is not None and b.speed is not None
    return Comparison(
        ks_force=stats.ks_distance(a.force, b.force).statistic,
        log_spectral_distance=log_spectral_distance(a, b) if known else float("nan"),
        ks_avalanche_size=stats.ks_distance(av[0].size, av[1].size).statistic,
        ks_avalanche_duration=stats.ks_distance(av[0].duration, av[1].duration).statistic,
        t_c_ratio=tc[0] / tc[1],
        dx_c_ratio=(tc[0] * a.speed) / (tc[1] * b.speed) if known else None,
    )


#: The distances of :func:`distances`, in order.
DISTANCES = (
    "KS of F/<F>",
    "spectral distance [decades]",
    "KS of release size/mean",
    "KS of release duration [s]",
    "|ln dx_c ratio|",
    "|ln <F> ratio|",
    "|ln std ratio|",
)


def distances(a: ForceSeries, b: ForceSeries) -> dict[str, float]:
    """Return the distances of :data:`DISTANCES` between two series sampled alike [-].

    As :func:`compare`, but release durations compared in seconds, unscaled (both series
    share one sampling interval, and durations over their means are lattices that a small
    difference of the means puts apart), and the scales as absolute log ratios, so that
    every distance is >= 0 and 0 for identical series.
    """
    c = compare(a, b)
    av = [avalanches.find_avalanches(s.force, s.dt, kind="release") for s in (a, b)]
    dur = (
        float(ks_2samp(av[0].duration, av[1].duration).statistic)
        if min(x.count for x in av)
        else math.nan
    )
    dxc = math.nan if c.dx_c_ratio is None else abs(math.log(c.dx_c_ratio))
    values = (
        c.ks_force,
        c.log_spectral_distance,
        c.ks_avalanche_size,
        dur,
        dxc,
        abs(math.log(a.force.mean() / b.force.mean())),
        abs(math.log(a.force.std() / b.force.std())),
    )
    return dict(zip(DISTANCES, values, strict=True))


#: Most label permutations of the verdict's test (all of them when there are fewer).
PERMUTATIONS = 2000


@dataclass(frozen=True)
class ReplicaVerdict:
    """A model's distances to the runs of a condition against the runs' own distances.

    Attributes
    ----------
    replica : dict of str -> ndarray
        Per distance, its values between every pair of replicas [-].
    model : dict of str -> ndarray
        Per distance, its values between every model series and every replica [-].
    rank : dict of str -> float
        Fraction of replica distances below the median model distance [-] (~0.5 for a model
        that is one more replica).
    pvalue : dict of str -> float
        Permutation p-value of the energy statistic (mean model-to-replica distance minus
        the mean within-group distance) [-]; NaN where a distance is undetermined.
    alpha : float
        Level of each test: 5 % over the number of distances (Bonferroni), so that a model
        that is one more replica fails any of them with probability <= 5 %.
    """

    replica: dict[str, np.ndarray]
    model: dict[str, np.ndarray]
    rank: dict[str, float]
    pvalue: dict[str, float]
    alpha: float

    @property
    def passed(self) -> dict[str, bool | None]:
        """Per distance: p >= alpha (``None`` where undetermined)."""
        return {
            k: None if not np.isfinite(p) else bool(p >= self.alpha) for k, p in self.pvalue.items()
        }

    @property
    def reproduces(self) -> bool | None:
        """True if every distance passes, False if one fails, None if any is undetermined."""
        passed = self.passed.values()
        if any(v is False for v in passed):
            return False
        return None if any(v is None for v in passed) else True

    def to_dict(self) -> dict:
        """JSON-ready: per distance the replica values, model median, rank, p-value, pass."""
        per = {
            k: {
                "replica_pairs": self.replica[k].tolist(),
                "model_median": float(np.median(self.model[k])),
                "rank": self.rank[k],
                "pvalue": self.pvalue[k],
                "passed": self.passed[k],
            }
            for k in DISTANCES
        }
        return {"distances": per, "alpha": self.alpha, "reproduces": self.reproduces}


def replica_verdict(replicas: list[ForceSeries], model: list[ForceSeries]) -> ReplicaVerdict:
    """Judge a model against the noise of one condition: its replicas' distances to each other.

    Parameters
    ----------
    replicas : list of ForceSeries
        Runs of one condition (other seeds, same parameters), >= 3.
    model : list of ForceSeries
        Model series sampled like them (same speed and interval and length), >= 2.

    Returns
    -------
    ReplicaVerdict
        Per distance of :data:`DISTANCES`, a permutation test of "the model series are
        exchangeable with the replicas": the energy statistic
        T = mean d(replica, model) - [mean d(replica pairs) + mean d(model pairs)] / 2 is
        large when the model lies farther from the replicas than they lie from each other;
        its p-value counts the relabellings of the pooled series with T at least as large
        (every relabelling when there are at most :data:`PERMUTATIONS`, else that many drawn
        with a fixed seed).
    """
    require(len(replicas) >= 3, f"the verdict needs >= 3 replicas, got {len(replicas)}")
    require(len(model) >= 2, f"the verdict needs >= 2 model series, got {len(model)}")
    pool = [*replicas, *model]
    size, k = len(pool), len(replicas)
    pair = {(i, j): distances(pool[i], pool[j]) for i, j in itertools.combinations(range(size), 2)}
    labels = _relabellings(size, k)
    rep, mod, rank, pvalue = {}, {}, {}, {}
    for name in DISTANCES:
        d = np.zeros((size, size))
        for (i, j), v in pair.items():
            d[i, j] = d[j, i] = v[name]
        rep[name] = d[:k, :k][np.triu_indices(k, 1)]
        mod[name] = d[:k, k:].ravel()
        if not np.isfinite(d).all():
            rank[name], pvalue[name] = math.nan, math.nan
            continue
        rank[name] = float(np.mean(rep[name] < np.median(mod[name])))
        stats_ = np.array([_energy(d, g) for g in labels])
        pvalue[name] = float(np.mean(stats_ >= stats_[0] - 1e-12))
    return ReplicaVerdict(rep, mod, rank, pvalue, 0.05 / len(DISTANCES))


def _relabellings(size: int, k: int) -> list[np.ndarray]:
    """Boolean masks of the first group: the observed one first, then the permutations."""
    first = np.arange(size) < k
    if math.comb(size, k) <= PERMUTATIONS:
        masks = [np.isin(np.arange(size), c) for c in itertools.combinations(range(size), k)]
        return [first, *[m for m in masks if not (m == first).all()]]
    rng = np.random.default_rng(0)  # fixed: the same runs give the same verdict
    return [first, *[rng.permutation(first) for _ in range(PERMUTATIONS - 1)]]


def _energy(d: np.ndarray, group: np.ndarray) -> float:
    """Mean between-group distance minus the mean of the two within-group means."""
    a, b = group, ~group
    within = [d[np.ix_(g, g)][np.triu_indices(int(g.sum()), 1)].mean() for g in (a, b)]
    return float(d[np.ix_(a, b)].mean() - 0.5 * sum(within))


def comparison_figure(a: ForceSeries, b: ForceSeries, labels: tuple[str, str]):
    """Overlaid P(F/<F>), collapsed spectra, C(dx) and scaled avalanche distributions."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from . import plots

    fig = Figure(figsize=(11, 8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2).ravel()
    known = a.speed is not None and b.speed is not None  # collapse both or neither
    for s, lab in zip((a, b), labels, strict=True):
        plots.plot_distribution(
            stats.force_distribution(s.force, scaled=True), axes[0], lab, logy=True
        )
        spec = spectra.power_spectrum(s.force, s.dt)
        if known:
            plots.plot_spectrum(spec, axes[1], lab, collapse="rate", omega0=s.speed)
        else:
            plots.plot_spectrum(spec, axes[1], lab)
        plots.plot_correlation(
            correlation.autocorrelation(s.force, s.dt),
            axes[2],
            lab,
            speed=s.speed if known else None,
        )
        plots.plot_avalanches(avalanches.find_avalanches(s.force, s.dt), axes[3], lab, scaled=True)
    titles = (
        "force distribution, scaled by the mean",
        "power spectrum" + (", against displacement (f/v)" if known else ""),
        "autocorrelation" + (" against displacement" if known else ""),
        "release avalanches, scaled by their means",
    )
    for k, (ax, title) in enumerate(zip(axes, titles, strict=True)):
        ax.set_title(f"({'abcd'[k]}) {title}", fontsize=10)
    if known:
        axes[1].set_xlabel("$f/v$ [1/m]")
        axes[1].set_ylabel("$v P$ [N$^2$ m/s per Hz]")
        dx_c = [
            correlation.correlation_time(correlation.autocorrelation(s.force, s.dt)).t_c * s.speed
            for s in (a, b)
        ]
        if np.isfinite(dx_c).any():  # an undetermined t_c leaves the automatic range
            axes[2].set_xlim(0, 10 * np.nanmax(dx_c))
    return fig
