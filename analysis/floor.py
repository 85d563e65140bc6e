"""Is <F> "close to zero" below gamma_c?  The paper's words held against a noise floor.

Geng & Behringer (Sec. III.B.1) describe the mean drag force below the critical packing fraction
as "close to zero, with a small amount of activity".  :func:`below_floor` tests that as a
number: the mean force below gamma_c against a noise floor the caller names, with the verdict
and its criterion in a :class:`FloorTest`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import positive
from .errors import require
from .transition import _inputs

#: Standard errors of the mean the upper or lower bound of :func:`below_floor` lies off [-].
FLOOR_Z = 2.0


@dataclass(frozen=True)
class FloorTest:
    """The mean force below gamma_c against a noise floor ("close to zero", paper Sec. III.B).

    Attributes
    ----------
    gamma_c : float
        Packing fraction below which points were averaged [-].
    count : int
        Points with gamma < gamma_c [-].
    mean : float
        Mean <F> of those points [N].
    stderr : float
        Standard error of ``mean`` [N].
    floor : float
        The noise floor it is held against [N].
    close_to_zero : bool or None
        True if mean + 2 stderr <= floor, False if mean - 2 stderr > floor, None otherwise.
    verdict : str
        One line: the verdict, the numbers and the criterion.
    criterion : str
        The rule in words.
    """

    gamma_c: float
    count: int
    mean: float
    stderr: float
    floor: float
    close_to_zero: bool | None
    verdict: str
    criterion: str


def below_floor(
    gamma: ArrayLike,
    force: ArrayLike,
    gamma_c: float,
    floor: float,
    *,
    sigma: ArrayLike | None = None,
) -> FloorTest:
    """Test "the force is close to zero below gamma_c": the mean <F> there against a floor.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fractions [-].
    force : (n,) array_like
        Mean drag force at each [N].
    gamma_c : float
        Critical packing fraction [-], > 0; points with gamma < gamma_c are averaged.
    floor : float
        Noise floor [N], > 0: the force the measurement cannot tell from zero, e.g. the gauge
        and solver floor (the mean force of a run with no medium in front of the tracer) or
        the replica-to-replica spread at the loosest packing.
    sigma : float or (n,) array_like, optional
        Standard errors of ``force`` [N], > 0; the mean's error is sqrt(sum sigma^2) / m for
        the m points below gamma_c.  Omitted: their standard deviation / sqrt(m) (needs
        m >= 2).

    Returns
    -------
    FloorTest
        Count, mean [N] and its standard error [N], the verdict and the criterion.

    Notes
    -----
    "Close to zero" if mean + 2 SE <= floor (the mean is below the floor at ~97.5 % one-sided
    confidence), "not close to zero" if mean - 2 SE > floor, and inconclusive if the interval
    mean +- 2 SE contains the floor.  Zero itself is not the test: with long runs any
    nonzero mean is significant, while the paper's statement is that the force below
    gamma_c is as small as the measurement resolves ("close to zero, with a small amount of
    activity", Sec. III.B.1).

    Examples
    --------
    >>> g = np.array([0.56, 0.58, 0.60, 0.62, 0.70, 0.75])
    >>> test = below_floor(g, [1e-4, 2e-4, 1e-4, 2e-4, 0.05, 0.1], 0.645, 1e-3, sigma=1e-4)
    >>> test.count, test.close_to_zero
    (4, True)
    """
    g, f, s = _inputs(gamma, force, sigma, min_points=1)
    gamma_c, floor = positive(gamma_c, "gamma_c"), positive(floor, "floor", "[N]")
    low = g < gamma_c
    m = int(low.sum())
    require(
        m >= (1 if s is not None else 2),
        f"{m} point(s) below gamma_c = {gamma_c:g}; the "
        f"test needs {'1' if s is not None else '2 (or sigma)'}",
    )
    mean = float(f[low].mean())
    se = float(
        np.sqrt(np.sum(s[low] ** 2)) / m if s is not None else f[low].std(ddof=1) / np.sqrt(m)
    )
    hi, lo = mean + FLOOR_Z * se, mean - FLOOR_Z * se
    close = True if hi <= floor else False if lo > floor else None
    word = {True: "close to zero", False: "not close to zero", None: "inconclusive"}[close]
    criterion = "close to zero if mean + 2 SE <= floor; not if mean - 2 SE > floor"
    verdict = (
        f"{word}: mean <F> below gamma_c = {gamma_c:g} is {mean:.3g} +- {se:.2g} N "
        f"({m} points) against the floor {floor:.3g} N ({criterion})"
    )
    return FloorTest(gamma_c, m, mean, se, floor, close, verdict, criterion)
