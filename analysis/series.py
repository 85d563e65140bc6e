"""The force series shared by the DEM, the spring model and gauge logs, and its start-up cut.

:class:`ForceSeries` is what every producer and reader hands to the pipeline: uniform sample
times [s], the force [N], the drive speed [m/s] when known, the run's source and parameters,
and any further columns (:func:`validate_samples` holds them to a uniform grid).  The force
units a user may give (:data:`FORCE_UNITS`, grams-force as the paper's) are converted here.
:func:`startup_cut` is the one rule of how much start-up drive is left out before any
statistic (:data:`DEM_TRANSIENT` of a DEM run, nothing of model runs and gauge logs unless
asked), with the cut and its reason in a :class:`StartupCut`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError

#: Standard gravity [m/s^2]; converts grams-force to newtons (1 gf = 9.80665e-3 N).
G_STANDARD = 9.80665
#: One gram-force [N] (the paper's force unit).
GF = G_STANDARD * 1e-3
#: Newtons per unit for the force units a user may give.
FORCE_UNITS = {"N": 1.0, "mN": 1e-3, "gf": GF, "kgf": G_STANDARD}
#: Largest force magnitude accepted [N]: squares of a long series of it still fit a double.
MAX_FORCE = 1e100
#: Start-up drive [m] left out of a DEM run's analysis unless the caller gives another: the
#: 3.5 cm (~4 mean diameters of the paper's 0.744/0.876 cm disks, which every shipped scene
#: uses) that every full shipped sweep (``scenes/sweeps/*.toml``) drops.  The DEM starts from
#: a packing at rest, so its force first builds up from zero.  Model series (already past
#: their own burn-in) and gauge logs (the lab chose where its log starts) drop nothing.
DEM_TRANSIENT = 0.035


@dataclass(frozen=True)
class ForceSeries:
    """A uniformly sampled drag-force series.

    Parameters
    ----------
    time : (n,) ndarray
        Sample times [s], strictly increasing with a constant step.
    force : (n,) ndarray
        Tangential drag force on the tracer [N].
    speed : float or None
        Drive (medium) speed at the tracer, v = 2 pi f r [m/s]; ``None`` when unknown, in
        which case lengths (correlation length, k_eff) cannot be formed.
    source : str
        What made the series: ``"model"``, ``"dem"`` or ``"gauge"``.
    parameters : dict
        The full parameter set that produced the series (JSON-serialisable), for provenance.
    extra : dict of str -> ndarray
        Further per-sample columns (e.g. plate angle [rad], tracer displacement [m]).
    """

    time: np.ndarray
    force: np.ndarray
    speed: float | None = None
    source: str = "unknown"
    parameters: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float)
        f = np.asarray(self.force, dtype=float)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "force", f)
        validate_samples(t, f)
        if self.speed is not None and not (np.isfinite(self.speed) and self.speed > 0):
            raise InputError(f"speed = {self.speed} must be a positive number of m/s")

    @property
    def dt(self) -> float:
        """Sampling interval [s]."""
        return float(self.time[1] - self.time[0])

    @property
    def duration(self) -> float:
        """Time spanned by the samples [s]."""
        return float(self.time[-1] - self.time[0])

    def with_speed(self, speed: float | None) -> ForceSeries:
        """Return a copy whose drive speed [m/s] is ``speed`` (``None`` keeps the stored one)."""
        if speed is None:
            return self
        return ForceSeries(self.time, self.force, speed, self.source, self.parameters, self.extra)


def validate_samples(time: np.ndarray, force: np.ndarray, *, rtol: float = 1e-3) -> None:
    """Check a series is 1-D, finite, at most ``MAX_FORCE``, 16+ samples long, uniformly sampled.

    Raises
    ------
    InputError
        Naming the first problem found.
    """
    if time.ndim != 1 or force.ndim != 1 or time.shape != force.shape:
        raise InputError(
            f"time and force must be 1-D of equal length, got {time.shape} and {force.shape}"
        )
    if time.size < 16:
        raise InputError(f"a force series needs at least 16 samples, got {time.size}")
    for name, arr in (("time", time), ("force", force)):
        if not np.isfinite(arr).all():
            bad = np.flatnonzero(~np.isfinite(arr))
            raise InputError(
                f"{name} has {bad.size} non-finite value(s) (NaN/inf), first at sample {bad[0]}"
            )
    big = float(np.max(np.abs(force)))
    if big > MAX_FORCE:
        raise InputError(
            f"force reaches {big:.3g} N, beyond {MAX_FORCE:g} N (its moments and "
            "spectrum would overflow); check the force unit"
        )
    steps = np.diff(time)
    lo, hi, dt = steps.min(), steps.max(), steps[0]
    if lo <= 0 or hi - lo > rtol * dt:
        raise InputError(
            "time must increase with a constant step (uniform sampling); "
            f"steps range from {lo:g} to {hi:g} s"
        )


@dataclass(frozen=True)
class StartupCut:
    """A series with its start-up left out, and what was left out.

    Attributes
    ----------
    series : ForceSeries
        The samples to analyse.
    transient : float
        Drive dropped [m].
    samples : int
        Samples dropped [-].
    duration : float
        Time dropped [s].
    default : bool
        Whether ``transient`` is the default rule (:func:`default_transient`) rather than
        given by the caller.
    """

    series: ForceSeries
    transient: float
    samples: int
    duration: float
    default: bool

    def note(self) -> str:
        """Say in words what was dropped (one line, for the output of a command)."""
        source = self.series.source
        why = f"the default for {source} series" if self.default else "as asked"
        if self.samples == 0:
            return f"start-up: nothing dropped ({why}; --transient-cm sets it)"
        return (
            f"start-up: first {100 * self.transient:.3g} cm of drive dropped ({self.samples} "
            f"samples, {self.duration:.4g} s; {why}; --transient-cm sets it)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record: ``transient_m``, ``samples``, ``duration_s``, ``default``."""
        return {
            "transient_m": self.transient,
            "samples": self.samples,
            "duration_s": self.duration,
            "default": self.default,
        }


def default_transient(series: ForceSeries) -> float:
    """Return the start-up drive [m] the analysis drops from ``series`` by default.

    ``DEM_TRANSIENT`` for DEM runs, none for other sources (model series and gauge logs).  A
    DEM run shorter than twice that (a test or tutorial run) loses its first half instead, with
    a warning: what is left may still hold the start-up.
    """
    if series.source != "dem":
        return 0.0
    if series.speed is None:
        return DEM_TRANSIENT
    return capped_transient(series.duration * series.speed, series.parameters.get("path"))


def capped_transient(drive: float, where: str | None = None) -> float:
    """Return the default start-up [m] of a DEM run of ``drive`` [m]: 3.5 cm, at most half.

    Examples
    --------
    >>> capped_transient(0.40), capped_transient(0.04)
    (0.035, 0.02)
    """
    if drive >= 2 * DEM_TRANSIENT:
        return DEM_TRANSIENT
    if where is not None:
        warnings.warn(
            f"{where}: {100 * drive:.3g} cm of drive is less than twice the "
            f"{100 * DEM_TRANSIENT:g} cm start-up the analysis drops from a DEM run; the first "
            "half is dropped instead, and the rest may still hold the start-up (run longer, or "
            "set --transient-cm)",
            stacklevel=3,
        )
    return 0.5 * drive


def startup_cut(series: ForceSeries, transient: float | None = None) -> StartupCut:
    """Leave out the start-up of ``series``: the one rule of every command, sweep and report.

    Parameters
    ----------
    series : ForceSeries
        The whole series.
    transient : float, optional
        Drive [m] to drop, >= 0; ``None`` takes :func:`default_transient`.  A positive value
        needs the series' drive speed.

    Returns
    -------
    StartupCut
        The rest of the series and what was dropped.
    """
    default = transient is None
    transient = default_transient(series) if default else float(transient)
    if not (np.isfinite(transient) and transient >= 0):
        raise InputError(f"--transient-cm {100 * transient:g}: must be a number >= 0")
    if transient > 0 and series.speed is None:
        if default:
            return StartupCut(series, 0.0, 0, 0.0, True)
        raise InputError(
            f"--transient-cm {100 * transient:g} needs the drive speed of "
            f"{series.parameters.get('path', 'the series')} (--speed)"
        )
    cut = drop_transient(series, transient)
    dropped = series.time.size - cut.time.size
    return StartupCut(cut, transient, dropped, dropped * series.dt, default)


def drop_transient(series: ForceSeries, displacement: float) -> ForceSeries:
    """Drop the samples before the medium has moved ``displacement`` [m] past the tracer.

    The DEM starts from a packing at rest, so the force first builds up from zero; that
    start-up is no part of the steady state the paper's statistics describe.  The
    displacement is ``v t`` with the series' drive speed (unknown speed: nothing is dropped).
    """
    if displacement <= 0 or series.speed is None:
        return series
    keep = series.time >= series.time[0] + displacement / series.speed
    if keep.sum() < 16:
        where = series.parameters.get("path")
        raise InputError(
            f"{where + ': ' if where else ''}a start-up (transient_cm) of "
            f"{100 * displacement:g} cm leaves {int(keep.sum())} samples of "
            f"{series.time.size} ({100 * series.duration * series.speed:.3g} cm of drive); "
            "a series needs >= 16 (lengthen the run or lower --transient-cm / transient_cm)"
        )
    extra = {k: v[keep] for k, v in series.extra.items()}
    return ForceSeries(
        series.time[keep], series.force[keep], series.speed, series.source, series.parameters, extra
    )
