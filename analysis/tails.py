"""Is a distribution's upper tail exponential?  The excess coefficient of variation.

The paper reads exponential tails off log-lin plots (P(F/<F>), Figs. 5b,d, 16; avalanche sizes
and durations, Fig. 9).  A number with an error bar for the same statement: above a threshold
``u`` an exponential law is memoryless, so the excess ``x - u`` of the values above ``u`` is
again exponential and its coefficient of variation std/mean is exactly 1.  Lighter tails give
less (a Gaussian above its mean: sqrt(pi/2 - 1) = 0.756; a uniform law: 1/sqrt(3) = 0.577),
heavier ones more (a Pareto law of index alpha > 2: sqrt(alpha/(alpha - 2)) > 1).

:func:`gamma_sum_cv` is the same statistic, exactly, for a sum of n independent exponential
terms scaled by its mean (a Gamma(n) variable, n itself drawn from a given distribution): how
much summing n exponential contacts narrows the tail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import gammaincc

from ._validate import samples
from .errors import require

#: Fewest values above the threshold for a tail estimate.
MIN_TAIL = 10


@dataclass(frozen=True)
class TailShape:
    """The excess over a threshold of the values in a distribution's upper tail.

    Attributes
    ----------
    threshold : float
        The threshold u [unit of the values].
    count : int
        Values above it [-].
    decay : float
        Mean excess E[x - u | x > u] [unit of the values]: the decay length of an
        exponential tail.
    cv : float
        std/mean of the excess [-]; 1 for an exponential tail, NaN with fewer than
        ``MIN_TAIL`` = 10 values above u.
    cv_err : float
        Bootstrap standard error of ``cv`` [-] (blocks of ``block`` consecutive values).
    """

    threshold: float
    count: int
    decay: float
    cv: float
    cv_err: float


def tail_shape(
    values: ArrayLike,
    *,
    threshold: float | None = None,
    block: int = 1,
    n_boot: int = 200,
    seed: int = 0,
) -> TailShape:
    """Coefficient of variation of the excess over ``threshold`` (1 = exponential tail).

    Parameters
    ----------
    values : (n,) array_like
        The sample, in its natural order (time order for a force series) [any unit].
    threshold : float, optional
        The threshold u [unit of values]; default the sample mean (for F/<F>: 1).
    block : int
        Length of the blocks of consecutive values the bootstrap resamples (>= 1): about the
        correlation time in samples for a force series, 1 for independent events.
    n_boot : int
        Bootstrap resamples (>= 2).
    seed : int
        Seed of the bootstrap's :func:`numpy.random.default_rng`.

    Returns
    -------
    TailShape
        ``threshold``, ``count``, ``decay`` [unit], ``cv`` [-] and ``cv_err`` [-].

    Notes
    -----
    For ``x > u``, ``P(x - u > s | x > u) = P(x > u + s) / P(x > u)``; for ``P(x > y) ~
    exp(-y / d)`` this is ``exp(-s / d)`` whatever ``u``, an exponential of mean and standard
    deviation ``d``.  The estimate needs no histogram bins, so no choice of bins can make a
    tail look straighter than it is.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> t = tail_shape(rng.exponential(2.0, 20_000))  # memoryless: cv = 1, decay = 2
    >>> bool(abs(t.cv - 1) < 3 * t.cv_err), round(t.decay, 1)
    (True, 2.0)
    >>> round(tail_shape(rng.normal(0.0, 1.0, 20_000)).cv, 2)  # sqrt(pi/2 - 1)
    0.76
    """
    x = samples(values, "values")
    u = float(np.mean(x)) if threshold is None else float(threshold)
    require(
        isinstance(block, int | np.integer) and block >= 1,
        f"block = {block!r} must be an integer >= 1",
    )
    require(
        isinstance(n_boot, int | np.integer) and n_boot >= 2,
        f"n_boot = {n_boot!r} must be an integer >= 2",
    )
    excess = x[x > u] - u
    if excess.size < MIN_TAIL:
        return TailShape(u, int(excess.size), float("nan"), float("nan"), float("nan"))
    cv = _cv(excess)
    return TailShape(
        u,
        int(excess.size),
        float(excess.mean()),
        cv,
        _boot_err(x, u, int(block), int(n_boot), seed),
    )


def _cv(excess: np.ndarray) -> float:
    return float(np.std(excess) / np.mean(excess))


def _boot_err(x: np.ndarray, u: float, block: int, n_boot: int, seed: int) -> float:
    """Return the standard deviation of the excess CV over block-bootstrap resamples."""
    n_blocks = max(2, x.size // block)
    blocks = x[: n_blocks * block].reshape(n_blocks, -1)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_boot):
        pick = blocks[rng.integers(0, n_blocks, n_blocks)].ravel()
        excess = pick[pick > u] - u
        if excess.size >= 2 and excess.mean() > 0:
            out.append(_cv(excess))
    return float(np.std(out)) if len(out) >= 2 else float("nan")


def gamma_sum_cv(counts: ArrayLike) -> float:
    """Excess CV above 1 of S/<S>, S a sum of N independent unit exponentials, N ~ ``counts``.

    Parameters
    ----------
    counts : (m,) array_like of int
        A sample of N (>= 0; e.g. the contacts on the tracer in each snapshot); N is drawn
        from its empirical distribution.  Zeros are terms S = 0 (they lower <S>).

    Returns
    -------
    float
        std/mean of S/<S> - 1 given S > <S> [-] (the limit of :func:`tail_shape` with
        ``threshold=1.0`` on a large sample); NaN when every count is 0.

    Notes
    -----
    Given N = n >= 1, S ~ Gamma(n, 1), and with m = <N> = <S> and Q the regularised upper
    incomplete gamma function, E[S^j; S > m] = n (n + 1) ... (n + j - 1) Q(n + j, m), so the
    moments of the excess e = S - m over S > m are, summed over the distribution of N,

    - M0 = E[Q(N, m)],
    - M1 = E[N Q(N + 1, m) - m Q(N, m)],
    - M2 = E[N (N + 1) Q(N + 2, m) - 2 m N Q(N + 1, m) + m^2 Q(N, m)],

    and the CV is sqrt(M2 M0 - M1^2) / M1 (the scale 1/m cancels).  One exponential (n = 1)
    gives 1, memorylessness; n -> infinity gives the Gaussian's sqrt(pi/2 - 1), slowly
    (the skewness falls as 2 / sqrt(n)): 0.94, 0.90, 0.84, 0.81 at n = 2, 3, 10, 30.

    Examples
    --------
    >>> round(gamma_sum_cv([1, 1, 1]), 12)
    1.0
    >>> round(gamma_sum_cv([40_000]), 2), round(float(np.sqrt(np.pi / 2 - 1)), 2)
    (0.76, 0.76)
    """
    n = np.asarray(counts, float).reshape(-1)
    require(n.size >= 1, "counts must not be empty")
    require(
        bool(np.all(np.isfinite(n) & (n >= 0) & (n == np.round(n)))),
        "counts must be whole numbers >= 0",
    )
    m = float(n.mean())
    if m == 0:
        return float("nan")
    n = n[n > 0]  # S = 0 never exceeds m > 0
    q0, q1, q2 = gammaincc(n, m), gammaincc(n + 1, m), gammaincc(n + 2, m)
    m0 = q0.sum()
    m1 = (n * q1 - m * q0).sum()
    m2 = (n * (n + 1) * q2 - 2 * m * n * q1 + m * m * q0).sum()
    return float(np.sqrt(max(m2 * m0 - m1 * m1, 0.0)) / m1)
