"""Plots of the analysis results, in the style of the paper's figures.

Every function draws on ``ax`` (a new figure when ``None``) and returns the Axes; none calls
``plt.show()``.  New figures are made with :class:`matplotlib.figure.Figure` on an Agg canvas,
so plotting works headless and never touches pyplot's global state; save them with
``ax.figure.savefig(path)``.  Forces are drawn in newtons unless ``force_unit`` names another
unit of :data:`analysis.series.FORCE_UNITS` (the paper uses grams-force, ``"gf"``).
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ._validate import choice
from .avalanches import (
    Avalanches,
    Histogram2D,
    duration_distribution,
    k_eff,
    rate_distribution,
    size_distribution,
)
from .correlation import Correlation, lag_to_displacement
from .errors import InputError
from .fits import LinearFit
from .series import FORCE_UNITS
from .spectra import Spectrum, collapse_by_amplitude, collapse_by_rate
from .stats import Distribution


def new_axes() -> Axes:
    """Return the Axes of a new figure on an Agg canvas (no pyplot, no window)."""
    fig = Figure(figsize=(5, 3.75), layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def plot_distribution(
    dist: Distribution,
    ax: Axes | None = None,
    label: str | None = None,
    *,
    logy: bool = False,
    quantity: str = "F",
    unit: str = "N",
    force_unit: str | None = None,
    **kw,
) -> Axes:
    r"""Plot a probability density, raw or collapsed (paper Figs. 5, 9, 17, 18).

    Parameters
    ----------
    dist : Distribution
        ``centers`` [unit], ``density`` [1/unit]; collapsed (dimensionless) if ``dist.scale``
        is set.
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    label : str, optional
        Legend label.
    logy : bool
        Logarithmic density axis, which shows exponential tails as straight lines; empty
        bins are left out (a gap in the line).
    quantity : str
        Symbol of the histogrammed quantity for the axis labels (TeX allowed), e.g. ``"F"``,
        ``r"\Delta F"``, ``r"\Delta t"``.
    unit : str
        SI unit of the raw quantity, for the labels (``"N"``, ``"s"``, ``"N/s"``).
    force_unit : str, optional
        Convert a force (or force-rate) axis from newtons to this unit (e.g. ``"gf"``); only
        for ``unit="N"`` (or ``"N/s"``).
    **kw
        Passed to :meth:`Axes.plot`.

    Returns
    -------
    Axes
    """
    ax = ax or new_axes()
    x, y = dist.centers, dist.density
    if dist.scale is not None:
        xlabel = rf"${quantity}/\langle {quantity}\rangle$"
        # the density of the scaled variable; "P <F>" read as "P of <F>"
        ylabel = rf"$P({quantity}/\langle {quantity}\rangle)$"
    else:
        if force_unit is not None and unit in ("N", "N/s"):
            per = unit[1:]  # "" or "/s": a force, or a force rate
            unit = choice(force_unit, "force_unit", tuple(FORCE_UNITS))
            x, y = x / FORCE_UNITS[unit], y * FORCE_UNITS[unit]
            unit += per
        xlabel, ylabel = f"${quantity}$ [{unit}]", f"$P({quantity})$ [1/{unit}]"
    if logy:  # an empty bin has no logarithm: a gap, not a line down to the axis
        y = np.where(y > 0, y, np.nan)
    ax.plot(x, y, label=label, **{"marker": "o", "ms": 3, "ls": "-", **kw})
    if logy:
        ax.set_yscale("log")
    ax.set(xlabel=xlabel, ylabel=ylabel)
    return _legend(ax, label)


def plot_spectrum(
    spec: Spectrum,
    ax: Axes | None = None,
    label: str | None = None,
    *,
    collapse: str | None = None,
    omega0: float | None = None,
    mean_square: float | None = None,
    force_unit: str = "N",
    **kw,
) -> Axes:
    """Plot a power spectrum on log-log axes, raw or collapsed (paper Figs. 6, 19, 24).

    Parameters
    ----------
    spec : Spectrum
        ``freq`` [Hz], ``psd`` [N^2/Hz].
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    label : str, optional
        Legend label.
    collapse : {None, "rate", "amplitude"}
        ``"rate"``: omega_0 P against f/omega_0 (needs ``omega0`` [Hz]); ``"amplitude"``:
        P/<F^2> against f (needs ``mean_square`` [N^2]).
    omega0 : float, optional
        Rotation rate [Hz] for ``collapse="rate"``.
    mean_square : float, optional
        <F^2> [N^2] for ``collapse="amplitude"``.
    force_unit : str
        Force unit of the raw and rate-collapsed power axes (default ``"N"``).
    **kw
        Passed to :meth:`Axes.loglog`.

    Returns
    -------
    Axes
    """
    ax = ax or new_axes()
    collapse = choice(collapse, "collapse", (None, "rate", "amplitude"))
    unit = choice(force_unit, "force_unit", tuple(FORCE_UNITS))
    k = FORCE_UNITS[unit] ** 2
    if collapse == "rate":
        x, y = collapse_by_rate(spec, omega0)
        labels = (r"$f/\omega_0$", rf"$\omega_0 P$ [{unit}$^2$]")
        y = y / k
    elif collapse == "amplitude":
        x, y = collapse_by_amplitude(spec, mean_square)
        labels = ("$f$ [Hz]", r"$P/\langle F^2\rangle$ [1/Hz]")
    else:
        x, y = spec.freq, spec.psd / k
        labels = ("$f$ [Hz]", f"PSD [{unit}$^2$/Hz]")
    pos = x > 0  # the f = 0 bin holds only the removed mean
    ax.loglog(x[pos], y[pos], label=label, **kw)
    ax.set(xlabel=labels[0], ylabel=labels[1])
    return _legend(ax, label)


def plot_correlation(
    corr: Correlation,
    ax: Axes | None = None,
    label: str | None = None,
    *,
    speed: float | None = None,
    **kw,
) -> Axes:
    """Plot C(t), or C against the medium displacement v t if ``speed`` is given (Fig. 7).

    Parameters
    ----------
    corr : Correlation
        ``lag`` [s], ``c`` [-].
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    label : str, optional
        Legend label.
    speed : float, optional
        Drive speed [m/s]; the x axis becomes dx = v t [m] (the collapse of Fig. 7b).
    **kw
        Passed to :meth:`Axes.plot`.

    Returns
    -------
    Axes
    """
    ax = ax or new_axes()
    if speed is None:
        x, xlabel = corr.lag, "$t$ [s]"
    else:
        x, xlabel = lag_to_displacement(corr, speed), r"$\Delta x = v t$ [m]"
    ax.plot(x, corr.c, label=label, **kw)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set(xlabel=xlabel, ylabel="$C/C(0)$")
    return _legend(ax, label)


def plot_avalanches(
    av: Avalanches,
    ax: Axes | None = None,
    label: str | None = None,
    *,
    quantity: str = "size",
    scaled: bool = False,
    bins=None,
    logy: bool = True,
    force_unit: str | None = None,
    **kw,
) -> Axes:
    """Plot the size, duration or rate distribution of avalanches (Figs. 9, 12a, 25, 26a).

    Parameters
    ----------
    av : Avalanches
        Output of :func:`analysis.avalanches.find_avalanches`.
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    label : str, optional
        Legend label.
    quantity : {"size", "duration", "rate"}
        Which distribution.
    scaled : bool
        Divide by the mean (the paper's collapse).
    bins : optional
        Bins as in the matching ``*_distribution`` function (its default if ``None``).
    logy : bool
        Log density axis (default, as the paper's log-lin plots).
    force_unit : str, optional
        Draw sizes (and rates, per second) in this force unit (e.g. ``"gf"``).
    **kw
        Passed to :meth:`Axes.plot`.

    Returns
    -------
    Axes
    """
    quantity = choice(quantity, "quantity", ("size", "duration", "rate"))
    func, symbol, unit = {
        "size": (size_distribution, r"\Delta F", "N"),
        "duration": (duration_distribution, r"\Delta t", "s"),
        "rate": (rate_distribution, r"\Delta F/\Delta t", "N/s"),
    }[quantity]
    dist = func(av, scaled=scaled) if bins is None else func(av, bins=bins, scaled=scaled)
    return plot_distribution(
        dist,
        ax,
        label,
        logy=logy,
        quantity=symbol,
        unit=unit,
        force_unit=force_unit if quantity != "duration" else None,
        **kw,
    )


def plot_histogram2d(
    hist: Histogram2D,
    ax: Axes | None = None,
    label: str | None = None,
    *,
    cmap: str = "gray_r",
    force_unit: str = "N",
    **kw,
) -> Axes:
    """Greyscale map of the size-duration density, size up, duration across (Fig. 11).

    Parameters
    ----------
    hist : Histogram2D
        Output of :func:`analysis.avalanches.size_duration_histogram`.
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    label : str, optional
        Used as the axes title.
    cmap : str
        Colour map; the default white-to-black matches the paper.
    force_unit : str
        Unit of the (unscaled) size axis and of the density (default ``"N"``; ``"gf"``).
    **kw
        Passed to :meth:`Axes.pcolormesh`.

    Returns
    -------
    Axes
    """
    ax = ax or new_axes()
    unit = choice(force_unit, "force_unit", tuple(FORCE_UNITS))
    k = 1.0 if hist.scaled else FORCE_UNITS[unit]
    mesh = ax.pcolormesh(
        hist.duration_edges, hist.size_edges / k, hist.density * k, cmap=cmap, **kw
    )
    if hist.scaled:
        ax.set(xlabel=r"$\Delta t/\overline{\Delta t}$", ylabel=r"$\Delta F/\overline{\Delta F}$")
        cbar = "density [-]"
    else:
        ax.set(xlabel=r"$\Delta t$ [s]", ylabel=rf"$\Delta F$ [{unit}]")
        cbar = f"density [1/({unit} s)]"
    ax.figure.colorbar(mesh, ax=ax, label=cbar)
    if label:
        ax.set_title(label)
    return ax


def plot_k_eff(
    speeds: ArrayLike,
    peak_rates: ArrayLike,
    fit: LinearFit | None = None,
    ax: Axes | None = None,
    label: str | None = None,
    *,
    force_unit: str = "N",
    **kw,
) -> Axes:
    """Plot rate peaks against drive speed with the k_eff line (paper Figs. 12b, 26b).

    Parameters
    ----------
    speeds : (m,) array_like
        Drive speeds [m/s].
    peak_rates : (m,) array_like
        Rate peaks [N/s] (:func:`analysis.avalanches.rate_peak`).
    fit : LinearFit, optional
        The k_eff fit; computed with :func:`analysis.avalanches.k_eff` if omitted.
    ax : Axes, optional
        Where to draw; a new figure if omitted.
    label : str, optional
        Legend label of the points; the line is labelled with k_eff [N/m] (and in
        ``force_unit`` per mm when that is not N).
    force_unit : str
        Unit of the rate axis, ``force_unit``/s (default ``"N"``; the paper's ``"gf"``).
    **kw
        Passed to :meth:`Axes.plot` for the points.

    Returns
    -------
    Axes
    """
    ax = ax or new_axes()
    unit = choice(force_unit, "force_unit", tuple(FORCE_UNITS))
    k = FORCE_UNITS[unit]
    v, r = np.asarray(speeds, dtype=float), np.asarray(peak_rates, dtype=float)
    fit = fit or k_eff(v, r)
    ax.plot(v, r / k, label=label, **{"marker": "o", "ls": "none", **kw})
    grid = np.linspace(0.0, v.max() * 1.05, 50)
    err = "" if np.isnan(fit.stderr) else rf" $\pm$ {fit.stderr:.3g}"
    text = rf"$k_{{eff}}$ = {fit.slope:.3g}{err} N/m"
    if unit != "N":  # the slope of the drawn line, in the axis' own units
        text += f" = {fit.slope * 1e-3 / k:.3g} {unit}/mm"
    ax.plot(grid, (fit.intercept + fit.slope * grid) / k, "k--", label=text)
    ax.set(xlabel="$v$ [m/s]", ylabel=rf"rate peak $\Delta F/\Delta t$ [{unit}/s]")
    ax.legend()
    return ax


def _legend(ax: Axes, label: str | None) -> Axes:
    if label is not None:
        ax.legend()
    return ax


def check_image_name(path, option: str = "--out") -> None:
    """Refuse an image file name matplotlib cannot write (or a directory), before any work."""
    from pathlib import Path

    from matplotlib.backend_bases import FigureCanvasBase

    path = Path(path)
    if path.is_dir():
        raise InputError(
            f"{option} {path}: is a directory; give an image file name such as "
            f"{path / 'figure.png'}"
        )
    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix.lstrip(".").lower() not in formats:
        raise InputError(
            f"{option} {path}: unknown image format {path.suffix or '(none)'!r}; "
            f"use one of {', '.join('.' + f for f in sorted(formats))}"
        )
