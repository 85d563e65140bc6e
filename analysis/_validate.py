"""Input checks shared by the analysis functions.

Each check raises :class:`~analysis.errors.InputError` with one line naming the argument, the
offending value and what is allowed, so the command line can print it as is.
"""

from __future__ import annotations

import numpy as np

from .errors import require


def samples(values, name: str, *, min_size: int = 2) -> np.ndarray:
    """Return ``values`` as a finite 1-D float array of at least ``min_size`` entries."""
    arr = np.asarray(values, dtype=float)
    require(arr.ndim == 1, f"{name} must be 1-D, got shape {arr.shape}")
    require(arr.size >= min_size, f"{name} has {arr.size} value(s), needs at least {min_size}")
    # One pass over the data; np.isfinite(arr).all() is ~10 ms for 10^7 samples.
    if not np.isfinite(arr).all():
        bad = np.flatnonzero(~np.isfinite(arr))
        require(
            False, f"{name} has {bad.size} non-finite value(s) (NaN/inf), first at index {bad[0]}"
        )
    return arr


def positive(value, name: str, unit: str = "") -> float:
    """Return ``value`` as a float after checking it is finite and > 0."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        out = float("nan")
    require(
        np.isfinite(out) and out > 0,
        f"{name} = {value!r} must be a finite number > 0{' ' + unit if unit else ''}",
    )
    return out


def choice(value, name: str, allowed: tuple[str, ...]) -> str:
    """Return ``value`` after checking it is one of ``allowed``."""
    require(value in allowed, f"{name} = {value!r} is not one of {', '.join(map(repr, allowed))}")
    return value


def paired(x, y, sigma, names: tuple[str, str] = ("x", "y")):
    """Return ``x``, ``y`` as finite 1-D float arrays of equal length, and ``sigma`` per point.

    ``sigma`` (the standard errors of ``y``, a scalar or one per point) is broadcast to the
    shape of ``x`` and must be finite and > 0; ``None`` stays ``None``.
    """
    x = samples(x, names[0])
    y = samples(y, names[1])
    require(
        x.size == y.size,
        f"{names[0]} and {names[1]} must have equal lengths, got {x.size} and {y.size}",
    )
    if sigma is not None:
        sigma = np.broadcast_to(np.asarray(sigma, dtype=float), x.shape).copy()
        require(bool(np.all(np.isfinite(sigma) & (sigma > 0))), "sigma must be finite and > 0")
    return x, y, sigma
