"""The force series shared by the DEM, the spring model and gauge logs, and its start-up cut."""

from __future__ import annotations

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
        raise InputError(
            f"transient_cm = {100 * displacement:g} leaves {int(keep.sum())} "
            f"samples of {series.time.size}; a series needs >= 16 (lengthen the "
            "run or lower transient_cm)"
        )
    extra = {k: v[keep] for k, v in series.extra.items()}
    return ForceSeries(
        series.time[keep], series.force[keep], series.speed, series.source, series.parameters, extra
    )
