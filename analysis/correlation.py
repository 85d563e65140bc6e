"""Force autocorrelation, its exponential decay time t_c and the correlation length v t_c.

Section III.A.2 of Geng & Behringer: C(t) of the mean-removed force drops exponentially,
C(t) = A_0 exp(-t/t_c), then fluctuates about zero (Fig. 7a); with the lag converted to the
displacement of the medium, dx = v t, curves at all rates collapse and define a length
dx_c = v t_c of about one disk diameter (Fig. 7b).  C and the power spectrum are a
Wiener-Khinchin pair: the exponential gives the Lorentzian 2 t_c / (1 + (omega t_c)^2).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from numpy.typing import ArrayLike
from scipy.optimize import curve_fit

from ._validate import positive, samples
from .errors import require

#: C falls below this level at the end of the default fit window (one t_c of an exponential).
DECAY_LEVEL = float(np.exp(-1.0))


@dataclass(frozen=True)
class Correlation:
    """Normalised autocorrelation of a force series.

    Attributes
    ----------
    lag : (m,) ndarray
        Time lags k dt, k = 0 .. max_lag [s].
    c : (m,) ndarray
        C(lag) / C(0) of the mean-removed force [-]; ``c[0] == 1``.
    variance : float
        C(0), the population variance of the force [N^2].
    n : int
        Length of the series it was computed from [samples] (sets the sampling error).
    """

    lag: np.ndarray
    c: np.ndarray
    variance: float
    n: int


@dataclass(frozen=True)
class ExpFit:
    """Exponential fit A_0 exp(-t/t_c) to the initial decay of C(t).

    Attributes
    ----------
    t_c : float
        Correlation time [s]; NaN when C never decayed within the computed lags.
    stderr : float
        Standard error of ``t_c`` [s] (sampling plus fit error; see
        :func:`correlation_time`).
    amplitude : float
        A_0 [-] (close to 1 for an exponential C).
    window : tuple of float
        (first, last) lag used in the fit [s].
    """

    t_c: float
    stderr: float
    amplitude: float
    window: tuple[float, float]


def autocorrelation(force: ArrayLike, dt: float, *, max_lag: int | None = None) -> Correlation:
    """Normalised autocorrelation C(t)/C(0) of the mean-removed force, by FFT.

    Parameters
    ----------
    force : (n,) array_like
        Drag force samples [N], uniformly spaced by ``dt``, finite, not constant, n >= 16.
    dt : float
        Sampling interval [s], > 0.
    max_lag : int, optional
        Largest lag [samples], 2 <= max_lag <= n - 1.  Default n // 2 (beyond it fewer than
        half the samples enter each product).

    Returns
    -------
    Correlation
        ``lag`` [s], ``c`` [-], ``variance`` [N^2], ``n``.

    Notes
    -----
    The biased estimator C(k) = (1/n) sum_{i=0}^{n-1-k} x_i x_{i+k} of x = F - <F> (the
    paper's <F(t) F(t + dt)>, mean removed), computed as the inverse FFT of |X|^2 with X the
    FFT of x zero-padded to at least 2n - 1 points, so there is no circular wrap-around.  The
    1/n normalisation (rather than 1/(n - k)) keeps C positive semi-definite and makes it the
    exact Fourier partner of the periodogram.  For few lags (max_lag <= n / 16) the same sums
    are taken block by block (:func:`_blocked_sums`): short FFTs that stay in the cache,
    ~n log(max_lag) rather than ~n log(n) work; the two agree to rounding (~1e-15 of C(0)).

    Examples
    --------
    An AR(1) series with x_{i+1} = 0.9 x_i + noise has C(k) = 0.9^k:

    >>> from scipy.signal import lfilter
    >>> x = lfilter([1], [1, -0.9], np.random.default_rng(0).normal(size=200_000))
    >>> corr = autocorrelation(x, 1.0, max_lag=5)
    >>> bool(np.allclose(corr.c, 0.9 ** np.arange(6), atol=0.01))
    True
    """
    x = samples(force, "force", min_size=16)
    dt = positive(dt, "dt", "s")
    n = x.size
    max_lag = n // 2 if max_lag is None else max_lag
    require(
        isinstance(max_lag, (int, np.integer)) and 2 <= max_lag <= n - 1,
        f"max_lag = {max_lag!r} must be an integer in [2, {n - 1}] samples",
    )
    x = x - x.mean()
    if max_lag <= n // 16:
        acov = _blocked_sums(x, max_lag) / n
    else:
        nfft = sfft.next_fast_len(2 * n - 1, real=True)
        power = np.abs(sfft.rfft(x, nfft))
        power *= power  # in place: at 10^7 samples each temporary costs ~0.1 s and 160 MB
        acov = sfft.irfft(power, nfft, overwrite_x=True)[: max_lag + 1] / n
    require(acov[0] > 0, "force is constant; its autocorrelation is undefined")
    return Correlation(np.arange(max_lag + 1) * dt, acov / acov[0], float(acov[0]), n)


def initial_decay(force: ArrayLike, dt: float, *, first_lags: int = 1024) -> Correlation:
    """Compute the autocorrelation over just the lags :func:`correlation_time` fits by default.

    Parameters
    ----------
    force : (n,) array_like
        Drag force samples [N], uniformly spaced by ``dt`` (as :func:`autocorrelation`).
    dt : float
        Sampling interval [s], > 0.
    first_lags : int
        Lags [samples] computed first, >= 2; multiplied by 8 until C falls below
        ``DECAY_LEVEL`` or the lags reach n // 2, the default of :func:`autocorrelation`.
        Up to 4096 lags cost the same (the blocks are at least 2^14 samples), so the default
        takes one pass for any t_c below ~1000 samples.

    Returns
    -------
    Correlation
        As :func:`autocorrelation`, up to a lag past the first one below ``DECAY_LEVEL``, so
        ``correlation_time(initial_decay(f, dt))`` equals
        ``correlation_time(autocorrelation(f, dt))`` (to rounding) at a fraction of the cost
        when t_c is short against the series (at 10^7 samples, t_c of tens of samples: ~10x).

    Examples
    --------
    >>> from scipy.signal import lfilter
    >>> x = lfilter([1], [1, -0.9], np.random.default_rng(0).normal(size=100_000))
    >>> fit = correlation_time(initial_decay(x, 1.0))
    >>> full = correlation_time(autocorrelation(x, 1.0))
    >>> bool(np.isclose(fit.t_c, full.t_c, rtol=1e-9))
    True
    """
    x = samples(force, "force", min_size=16)
    half = x.size // 2
    lags = max(2, min(int(first_lags), half))
    while True:
        corr = autocorrelation(x, dt, max_lag=lags)
        if lags >= half or np.any(corr.c < DECAY_LEVEL):
            return corr
        lags = min(8 * lags, half)


def _blocked_sums(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Return sum_i x_i x_{i+k} for k = 0 .. max_lag, block by block.

    Block j of x (length B) is cross-correlated with x[jB : jB + B + max_lag] by an FFT of
    length M >= B + max_lag (no wrap-around for k <= max_lag); the products are summed over
    blocks in frequency space and transformed back once.
    """
    n = x.size
    block = max(4 * max_lag, 1 << 14)
    m = sfft.next_fast_len(block + max_lag, real=True)
    nblocks = -(-n // block)
    padded = np.zeros(nblocks * block + max_lag)
    padded[:n] = x
    total = np.zeros(m // 2 + 1, dtype=complex)
    step = max(1, (1 << 21) // block)  # ~2M samples per pass: the spectra stay ~32 MB
    for j0 in range(0, nblocks, step):
        j1 = min(j0 + step, nblocks)
        starts = np.arange(j0, j1) * block
        heads = padded[starts[0] : starts[-1] + block].reshape(j1 - j0, block)
        tails = np.lib.stride_tricks.sliding_window_view(padded, block + max_lag)[starts]
        spec = sfft.rfft(tails, m, axis=1)
        spec *= np.conj(sfft.rfft(heads, m, axis=1))
        total += spec.sum(axis=0)
    return sfft.irfft(total, m)[: max_lag + 1]


def correlation_time(
    corr: Correlation, *, window: float | tuple[float, float] | None = None
) -> ExpFit:
    """Fit C(t) = A_0 exp(-t/t_c) over the initial decay of an autocorrelation.

    Parameters
    ----------
    corr : Correlation
        Output of :func:`autocorrelation`.
    window : float or (float, float), optional
        Lags to fit [s]: (t_lo, t_hi), or a single t_hi meaning (0, t_hi); must hold at least
        3 lags.  Default: from lag 0 up to and including the first lag at which C falls below
        ``DECAY_LEVEL`` = 1/e (one t_c of an exponential), extended to at least 3 lags.

    Returns
    -------
    ExpFit
        ``t_c`` [s], ``stderr`` [s], ``amplitude`` [-], ``window`` [s].  If C stays above 1/e
        over all computed lags (and no window is given), a ``RuntimeWarning`` is issued and
        ``t_c``, ``stderr`` and ``amplitude`` are NaN: the series is shorter than its
        correlation time, or ``max_lag`` was too small.

    Notes
    -----
    :func:`scipy.optimize.curve_fit` of A_0 exp(-t/t_c), both parameters > 0.  The values of
    C at neighbouring lags share most of their sampling noise, so the least-squares error
    alone is far too small (~15x for an OU process).  ``stderr`` therefore adds in quadrature
    the sampling error of this estimator for an exponentially correlated signal of duration
    T = n dt, 2 t_c sqrt(t_c / T): the Cramer-Rao bound t_c sqrt(2 t_c / T) of an
    Ornstein-Uhlenbeck process times sqrt(2), the loss of the least-squares window measured
    on simulated OU series (within +-15 %, see the tests).  The 1/e window was chosen because
    it gave the smaller scatter than a window to 1/e^2 on those series.  A t_c shorter than
    ``dt`` cannot be resolved (C drops below 1/e at the first lag).

    Examples
    --------
    >>> lag = np.arange(50) * 0.1
    >>> fit = correlation_time(Correlation(lag, np.exp(-lag / 0.75), 1.0, 10**6))
    >>> round(fit.t_c, 6), fit.window
    (0.75, (0.0, 0.8))
    """
    lag, c = corr.lag, corr.c
    if window is None:
        below = np.flatnonzero(c < DECAY_LEVEL)
        if below.size == 0:
            warnings.warn(
                f"C(t) stays above 1/e up to the last lag {lag[-1]:g} s; t_c is "
                "undetermined (series too short or max_lag too small)",
                RuntimeWarning,
                stacklevel=2,
            )
            return ExpFit(np.nan, np.nan, np.nan, (float(lag[0]), float(lag[-1])))
        sel = slice(0, max(below[0], 2) + 1)
    else:
        require(
            np.shape(window) in ((), (2,)), f"window = {window!r} must be t_hi or (t_lo, t_hi) in s"
        )
        lo, hi = (0.0, window) if np.ndim(window) == 0 else window
        sel = (lag >= lo) & (lag <= hi)
        require(
            np.count_nonzero(sel) >= 3,
            f"window = {window!r} s holds "
            f"{np.count_nonzero(sel)} lags (step {lag[1] - lag[0]:g} s), needs at least 3",
        )
    t, y = lag[sel], c[sel]
    guess = max(t[-1] - t[0], lag[1] - lag[0])
    (amp, t_c), cov = curve_fit(_exp, t, y, p0=(1.0, guess), bounds=(0, np.inf))
    sampling = 2 * t_c * np.sqrt(t_c / (corr.n * (lag[1] - lag[0])))
    stderr = float(np.hypot(np.sqrt(cov[1, 1]), sampling))
    return ExpFit(float(t_c), stderr, float(amp), (float(t[0]), float(t[-1])))


def correlation_length(t_c: float, speed: float) -> float:
    """Correlation length dx_c = v t_c [m] (paper Fig. 7b).

    Parameters
    ----------
    t_c : float
        Correlation time [s], >= 0 (NaN passes through, e.g. from an undetermined fit).
    speed : float
        Drive speed of the medium at the tracer, v = 2 pi f r [m/s], > 0.

    Returns
    -------
    float
        v t_c [m].

    Examples
    --------
    >>> correlation_length(2.0, 0.5e-3)
    0.001
    """
    speed = positive(speed, "speed", "m/s")
    require(np.isnan(t_c) or t_c >= 0, f"t_c = {t_c!r} must be >= 0 s")
    return float(t_c) * speed


def lag_to_displacement(corr: Correlation, speed: float) -> np.ndarray:
    """Convert the lags of an autocorrelation to medium displacements dx = v t [m].

    Parameters
    ----------
    corr : Correlation
        ``lag`` [s].
    speed : float
        Drive speed v [m/s], > 0.

    Returns
    -------
    (m,) ndarray
        Displacements [m], for plotting C against dx (the collapse of Fig. 7b).

    Examples
    --------
    >>> corr = Correlation(np.array([0.0, 1.0, 2.0]), np.ones(3), 1.0, 3)
    >>> lag_to_displacement(corr, 0.25).tolist()
    [0.0, 0.25, 0.5]
    """
    return corr.lag * positive(speed, "speed", "m/s")


def _exp(t, amp, t_c):
    return amp * np.exp(-t / t_c)
