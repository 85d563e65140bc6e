"""Is a run long enough for its statistics?  Correlation times and events, against the errors.

Every statistic of a force series rests on a number of independent pieces: the correlation
time t_c and the mean <F> on the T / t_c correlation times the series spans, the event
statistics (sizes, durations, the rate peak that gives k_eff) on the number of events.
:func:`length_notes` says, in one line each, which of them rest on too few, and how much
longer to run; :func:`check_length` computes the two counts of a series first.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from . import avalanches, correlation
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
