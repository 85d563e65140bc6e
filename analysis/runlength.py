"""Is a run long enough for its statistics?  Correlation times and events, against the errors.

Every statistic of a force series rests on a number of independent pieces: the correlation
time t_c and the mean <F> on the T / t_c correlation times the series spans, the event
statistics (sizes, durations, the rate peak that gives k_eff) on the number of events.
:func:`length_notes` says, in one line each, which of them rest on too few, and how much
longer to run; :func:`check_length` computes the two counts of a series first.

A run long enough for its errors may still drift: :func:`levelling` reads several long runs of
one condition in windows of drive, finds the displacement from which <F> no longer changes
(a common slope of ln <F> with one intercept per run, within noise over at least a stated
span), and says how far an earlier analysed window sits below or above that level
(:class:`Levelling`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import t as student_t

from . import avalanches, correlation
from .errors import require
from .inference import paired_slope
from .series import ForceSeries

#: Correlation times a run must span [-].  Over N = T / t_c of them the relative standard
#: error of t_c (hence of dx_c and of a dx_c ratio) is 2 / sqrt(N) (the sampling error of
#: :func:`analysis.correlation.correlation_time`), and that of <F> is sqrt(2 / N) std / <F>
#: (N / 2 independent samples of an exponentially correlated signal): 100 keep t_c to 20 %
#: and <F> to 0.14 std.  A 3 cm run of the paper's cell (dx_c ~ 0.25 cm) spans ~12.
MIN_CORRELATION_TIMES = 100
#: Events (releases or build-ups) an event statistic needs [-]: the mean of N sizes with a
#: spread about as large as their mean (exponential-like, as in the paper's Figs. 12-13) has a
#: relative error ~ 1 / sqrt(N): 100 events keep it at 10 %.
MIN_EVENTS = 100


@dataclass(frozen=True)
class RunLength:
    """How many independent pieces a series' statistics rest on, and what that means.

    Attributes
    ----------
    correlation_times : float
        T / t_c [-] (NaN when t_c is undetermined).
    events : int
        The smaller of the release and build-up counts [-].
    longer : float
        Factor by which the run should be longer to reach both thresholds [-] (1 if it does).
    notes : tuple of str
        One line per statistic that rests on too little; empty when the run is long enough.
    """

    correlation_times: float
    events: int
    longer: float
    notes: tuple[str, ...]


def length_notes(
    duration: float,
    t_c: float,
    releases: int,
    buildups: int,
    *,
    speed: float | None = None,
    startup: float = 0.0,
) -> RunLength:
    """Say which statistics of a series of ``duration`` rest on too few pieces.

    Parameters
    ----------
    duration : float
        Time the analysed series spans [s].
    t_c : float
        Its correlation time [s]; NaN when undetermined (C(t) never decayed).
    releases, buildups : int
        Numbers of release and build-up events [-].
    speed : float, optional
        Drive speed [m/s]: the advice is then also in cm of drive.
    startup : float
        Start-up drive left out before the analysed part [m], added to the advice.

    Returns
    -------
    RunLength
        The counts, the factor to run longer and one note per shortfall.

    Examples
    --------
    >>> length_notes(100.0, 1.0, 500, 500).notes
    ()
    >>> print(length_notes(25.0, 1.0, 500, 500).notes[0])  # doctest: +NORMALIZE_WHITESPACE
    t_c, dx_c and <F> rest on 25 correlation times (< 100: t_c to +-40 %); run 4x longer:
    >= 100 s analysed
    """
    n_corr = duration / t_c if math.isfinite(t_c) and t_c > 0 else math.nan
    events = int(min(releases, buildups))
    need_corr = MIN_CORRELATION_TIMES / n_corr if math.isfinite(n_corr) else math.inf
    need_events = MIN_EVENTS / events if events > 0 else math.inf
    longer = max(1.0, need_corr, need_events)

    def advice(factor: float) -> str:
        if not math.isfinite(factor):
            return "run much longer"
        if speed is None:
            return f"run {factor:.2g}x longer: >= {factor * duration:.3g} s analysed"
        after = f" after the {100 * startup:.3g} cm start-up" if startup > 0 else ""
        return (
            f"run {factor:.2g}x longer: >= {100 * factor * duration * speed:.3g} cm of drive "
            f"({factor * duration:.3g} s) analysed{after}"
        )

    notes = []
    if not need_corr <= 1:
        if math.isfinite(n_corr):
            notes.append(
                f"t_c, dx_c and <F> rest on {n_corr:.3g} correlation times "
                f"(< {MIN_CORRELATION_TIMES}: t_c to +-{200 / math.sqrt(n_corr):.2g} %); "
                + advice(need_corr)
            )
        else:
            notes.append("t_c is undetermined: C(t) never fell to 1/e; " + advice(need_corr))
    if not need_events <= 1:
        notes.append(
            f"the event statistics rest on {events} events (< {MIN_EVENTS}: their means to "
            f"+-{100 / math.sqrt(max(events, 1)):.2g} %); " + advice(need_events)
        )
    return RunLength(n_corr, events, longer, tuple(notes))


def check_length(series: ForceSeries, *, startup: float = 0.0) -> RunLength:
    """Count the correlation times and events of ``series`` and say if it is too short.

    Parameters
    ----------
    series : ForceSeries
        The series as analysed (start-up already left out).
    startup : float
        The start-up drive that was left out [m] (for the advice).

    Returns
    -------
    RunLength
        See :func:`length_notes`.
    """
    f, dt = series.force, series.dt
    with warnings.catch_warnings():  # an undetermined t_c is reported as a note
        warnings.simplefilter("ignore", RuntimeWarning)
        t_c = correlation.correlation_time(correlation.initial_decay(f, dt)).t_c
    counts = [
        avalanches.find_avalanches(f, dt, kind=kind).size.size for kind in ("release", "buildup")
    ]
    return length_notes(series.duration, t_c, *counts, speed=series.speed, startup=startup)


@dataclass(frozen=True)
class Levelling:
    """Where <F> of several long runs of one condition stops changing along the drive.

    Attributes
    ----------
    window : float
        Length of the windows of drive [m].
    starts : (w,) ndarray
        Drive displacement at the start of each window [m].
    means : (runs, w) ndarray
        <F> of each run in each window [N].
    level_from : float
        The earliest window start from which the common slope of ln <F> is within noise over
        at least ``min_span`` to the end [m]; NaN when no such start exists (still drifting).
    slope, half_width : float
        d ln <F> / dx and the half-width of its interval over the windows from ``level_from``
        (or over the last ``min_span`` when there is none) [1/m].
    compared : tuple of float
        (ratio, low, high): <F> over the compared window over <F> from ``level_from`` on,
        geometric mean over runs and its Student-t interval [-]; NaN without a level or a
        window to compare.
    level : float
        Confidence level of the intervals [-].
    min_span : float
        Drive the level had to hold over [m].
    """

    window: float
    starts: np.ndarray
    means: np.ndarray
    level_from: float
    slope: float
    half_width: float
    compared: tuple[float, float, float]
    level: float
    min_span: float

    @property
    def relative(self) -> np.ndarray:
        """Each window's <F> over the run's <F> from ``level_from`` on (or its last span) [-]."""
        first = self.first_level_window
        return self.means / self.means[:, first:].mean(axis=1, keepdims=True)

    @property
    def first_level_window(self) -> int:
        """Index of the window at ``level_from`` (of the last ``min_span`` without a level)."""
        if math.isfinite(self.level_from):
            return int(np.searchsorted(self.starts, self.level_from - 1e-12 * self.window))
        return max(0, self.starts.size - _windows(self.min_span, self.window))


def levelling(
    displacements: list[ArrayLike],
    forces: list[ArrayLike],
    *,
    window: float,
    min_span: float,
    compare: tuple[float, float] | None = None,
    level: float = 0.95,
) -> Levelling:
    """Find the drive from which <F> of several runs of one condition is level.

    Parameters
    ----------
    displacements : list of (n_i,) array_like
        Drive displacement of each run's samples [m], increasing (the start-up already
        dropped or not: windows start at the latest first displacement of the runs).
    forces : list of (n_i,) array_like
        The runs' gauge force [N].
    window : float
        Window length [m]; much longer than the correlation length, so window means are
        independent given the drift.
    min_span : float
        Drive a level must hold over, to the runs' common end [m] (a short tail of windows is
        within noise whatever the drift, so the search stops before it).
    compare : (float, float), optional
        A window [lo, hi) of drive [m] (e.g. what a shorter run analyses) to set against the
        level.
    level : float
        Confidence level [-].

    Returns
    -------
    Levelling

    Notes
    -----
    ln <F> in each window is fitted as c_run + b x over the windows from a candidate start to
    the end, one intercept per run (the runs are different packings: their levels differ, the
    drift is taken common), b's interval from the within-run residuals (Student t).  The
    level starts at the first candidate whose interval holds 0.

    Examples
    --------
    >>> x = np.linspace(0, 1.2, 12001)
    >>> rng = np.random.default_rng(0)
    >>> f = [1 - 0.3 * np.exp(-x / 0.1) + 0.01 * rng.normal(size=x.size) for _ in range(3)]
    >>> lv = levelling([x] * 3, f, window=0.1, min_span=0.4, compare=(0.0, 0.4))
    >>> 0.4 <= lv.level_from <= 0.7, lv.compared[0] < 1
    (True, True)
    """
    require(len(displacements) == len(forces) >= 2, "levelling needs >= 2 runs (got fewer)")
    require(window > 0 and min_span >= window, "min_span must be >= window > 0")
    xs = [np.asarray(x, float) for x in displacements]
    fs = [np.asarray(f, float) for f in forces]
    start = max(float(x[0]) for x in xs)
    end = min(float(x[-1]) for x in xs)
    count = int((end - start) // window)
    require(
        count * window >= min_span,
        f"the runs share {100 * (end - start):.3g} cm of drive, less than min_span "
        f"{100 * min_span:.3g} cm",
    )
    starts = start + window * np.arange(count)
    means = np.array(
        [
            [f[(x >= s) & (x < s + window)].mean() for s in starts]
            for x, f in zip(xs, fs, strict=True)
        ]
    )
    span = _windows(min_span, window)
    runs = np.repeat(np.arange(len(fs)), count)
    centres = np.tile(starts + window / 2, len(fs))
    ln = np.log(means).ravel()
    found, fit = math.nan, None
    for i in range(count - span + 1):
        keep = np.tile(np.arange(count) >= i, len(fs))
        fit = paired_slope(centres[keep], ln[keep], runs[keep], level)
        if math.isfinite(fit.half_width) and abs(fit.slope) <= fit.half_width:
            found = float(starts[i])
            break
    lv = Levelling(
        window, starts, means, found, fit.slope, fit.half_width, (math.nan,) * 3, level, span
    )
    if compare is None or not math.isfinite(found):
        return lv
    lo, hi = compare
    plateau = lv.means[:, lv.first_level_window :].mean(axis=1)
    early = np.array([f[(x >= lo) & (x < hi)].mean() for x, f in zip(xs, fs, strict=True)])
    r = np.log(early / plateau)
    half = float(student_t.ppf(0.5 + level / 2, r.size - 1) * r.std(ddof=1) / math.sqrt(r.size))
    c = float(r.mean())
    return Levelling(
        window,
        starts,
        means,
        found,
        fit.slope,
        fit.half_width,
        (math.exp(c), math.exp(c - half), math.exp(c + half)),
        level,
        min_span,
    )


def _windows(span: float, window: float) -> int:
    return int(math.ceil(span / window - 1e-9))
