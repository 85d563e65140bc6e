"""Distances between two force series on the shared pipeline (e.g. DEM against the model).

Every distance compares *shapes* in the units where the paper's collapses hold: forces over
their mean, spectra against displacement (f/v, v P), avalanche sizes and durations over their
means; the time scales are compared as ratios.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import avalanches, correlation, spectra, stats
from .errors import InputError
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
