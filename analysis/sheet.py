"""One run on one figure sheet: what a user looks at before any sweep (``analyze --plot``).

:func:`run_sheet` draws six panels of one force series with the functions of
:mod:`analysis.plots` -- the series, P(F/<F>), the spectrum with the band and line of its
fitted exponent, C against the medium displacement (or the lag), and the size and duration
distributions of the releases -- on a new :class:`~matplotlib.figure.Figure` (Agg canvas, no
pyplot state).  Forces are in grams-force, as in the paper, and labelled so.

Examples
--------
>>> import numpy as np
>>> from analysis.series import ForceSeries
>>> rng = np.random.default_rng(0)
>>> walk = np.abs(np.cumsum(rng.normal(size=4000)))  # a reflected random walk
>>> s = ForceSeries(np.arange(4000) * 0.01, 0.05 + 1e-4 * walk, 1e-3)
>>> fig = run_sheet(s, label="random walk")
>>> [ax.get_title(loc="left") for ax in fig.axes]
['a', 'b', 'c', 'd', 'e', 'f']
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from . import avalanches, correlation, plots, spectra, stats
from .pipeline import RunSummary, summarize
from .series import GF, ForceSeries


def run_sheet(series: ForceSeries, summary: RunSummary | None = None, *, label: str = "") -> Figure:
    """Draw the six-panel sheet of one force series; return the figure.

    Parameters
    ----------
    series : ForceSeries
        Force [N] sampled every ``series.dt`` [s]; with a speed [m/s], C is drawn against the
        medium displacement v t.
    summary : RunSummary, optional
        Its :func:`~analysis.pipeline.summarize` (computed if omitted): the spectral band and
        exponent, t_c and dx_c drawn on the panels.
    label : str
        Named in the sheet's title (e.g. the file name).

    Returns
    -------
    Figure
        2 x 3 panels, a-f, on an Agg canvas; save with ``fig.savefig(path)``.
    """
    s = summary if summary is not None else summarize(series, label=label)
    fig = Figure(figsize=(14.0, 7.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3).ravel()
    _series(axes[0], series)
    if s.mean > 0:
        plots.plot_distribution(
            stats.force_distribution(series.force, bins=40, scaled=True), axes[1], logy=True
        )
        grid = np.linspace(0, axes[1].get_xlim()[1], 50)
        axes[1].plot(grid, np.exp(-grid), "k:", label="exp(−x)")
        axes[1].legend(fontsize=8)
    _spectrum(axes[2], series, s)
    _correlation(axes[3], series, s)
    av = avalanches.find_avalanches(series.force, series.dt)
    if av.count >= 5:
        plots.plot_avalanches(av, axes[4], force_unit="gf", ms=3)
        plots.plot_avalanches(av, axes[5], quantity="duration", ms=3)
    for ax, title in zip(axes[4:], ("release sizes", "release durations"), strict=True):
        ax.set_title(f"{title} ({av.count} releases)", fontsize=10)
    for ax, letter in zip(axes, "abcdef", strict=True):
        ax.set_title(letter, loc="left", fontweight="bold")
    speed = "speed unknown" if series.speed is None else f"v = {1e3 * series.speed:.3g} mm/s"
    fig.suptitle(
        f"{label or s.label or 'force series'} [{series.source}; {series.force.size} samples, "
        f"dt = {series.dt:.3g} s, {speed}]: <F> = {s.mean / GF:.3g} gf, std = {s.std / GF:.3g} gf"
    )
    return fig


def _series(ax, series: ForceSeries) -> None:
    ax.plot(series.time, series.force / GF, lw=0.6, color="k")
    ax.set(xlabel="$t$ [s]", ylabel="$F$ [gf]", title="force series")


def _spectrum(ax, series: ForceSeries, s: RunSummary) -> None:
    spec = spectra.power_spectrum(series.force, series.dt)
    plots.plot_spectrum(spec, ax, force_unit="gf", color="0.3", lw=0.8)
    lo, hi = s.psd_band
    ax.axvspan(lo, hi, color="C0", alpha=0.15, label=f"fit band {lo:.3g}–{hi:.3g} Hz")
    if np.isfinite(s.psd_exponent):
        inside = (spec.freq >= lo) & (spec.freq <= hi)
        f0 = np.sqrt(lo * hi)
        p0 = np.exp(np.mean(np.log(spec.psd[inside] / GF**2)))  # the line through the band
        ff = np.array([lo, hi])
        ax.plot(
            ff,
            p0 * (ff / f0) ** s.psd_exponent,
            "C3-",
            lw=2,
            label=f"slope {s.psd_exponent:.2f} ± {s.psd_exponent_err:.2f}",
        )
    ax.set_title("power spectrum" + (" (band widened)" if s.psd_band_note else ""))
    ax.legend(fontsize=8)


def _correlation(ax, series: ForceSeries, s: RunSummary) -> None:
    corr = correlation.autocorrelation(series.force, series.dt)
    if series.speed is None:
        plots.plot_correlation(corr, ax, color="k")
        mark, text = s.correlation_time, f"t_c = {s.correlation_time:.3g} s"
    else:
        x = correlation.lag_to_displacement(corr, series.speed)
        ax.plot(1e3 * x, corr.c, color="k")
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set(xlabel=r"$\Delta x = v t$ [mm]", ylabel="$C/C(0)$")
        mark, text = 1e3 * (s.correlation_length or np.nan), "Δx_c = v t_c"
        text += f" = {mark:.3g} mm"
    if np.isfinite(mark):
        ax.axvline(mark, color="C3", ls="--", label=text)
        ax.set_xlim(0, min(ax.get_xlim()[1], 10 * mark))
        ax.legend(fontsize=8)
    ax.set_title("autocorrelation")
