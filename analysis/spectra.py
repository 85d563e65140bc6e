"""Power spectra of force series, their high-frequency exponent and the paper's two collapses.

Section III.A.2 of Geng & Behringer: P(omega) of the mean-removed force falls off as
omega^-alpha with alpha ~ 2 above a crossover and is flat below it (Fig. 6a); spectra at
different rotation rates omega_0 collapse when plotted as omega_0 P against omega/omega_0
(Fig. 6b), and spectra at different packing fractions collapse when divided by the mean square
amplitude <F^2> (Fig. 19b, Parseval's theorem).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal
from scipy import stats as _sps

from ._validate import positive, samples
from .errors import require

#: Points per decade of the logarithmic binning used by :func:`spectral_exponent`.
BINS_PER_DECADE = 10
#: Welch resolution steps 1/(nperseg dt) above 0 Hz where the default band may start.  Below,
#: each Hann-windowed segment's removed mean and trend add power: on a random walk +47 % at
#: step 2, +8 % at 4, < 2 % from 8 on, where the fitted slope is within 0.015 of the exact
#: one.  At 8 the default nperseg = 256 leaves exactly a factor 4 below Nyquist/4 (32 steps).
FLOOR_STEPS = 8


@dataclass(frozen=True)
class Spectrum:
    """A one-sided power spectral density.

    Attributes
    ----------
    freq : (m,) ndarray
        Frequencies [Hz], from 0 to the Nyquist frequency 1/(2 dt) in steps 1/(nperseg dt).
    psd : (m,) ndarray
        One-sided power spectral density of the mean-removed force [N^2/Hz];
        ``sum(psd) * (freq[1] - freq[0])`` is the variance [N^2].
    dt : float
        Sampling interval of the series [s].
    nperseg : int
        Welch segment length [samples].
    """

    freq: np.ndarray
    psd: np.ndarray
    dt: float
    nperseg: int


@dataclass(frozen=True)
class SpectralFit:
    """Log-log slope of a spectrum over a frequency band.

    Attributes
    ----------
    exponent : float
        d ln P / d ln f [-]: about -2 for a random walk or above the corner of a Lorentzian,
        0 for white noise (the paper's -alpha).
    stderr : float
        Standard error of ``exponent`` from the scatter of the binned points about the line
        [-]; it includes any curvature of the spectrum within the band.
    band : tuple of float
        (fmin, fmax) actually fitted [Hz].
    n_bins : int
        Number of logarithmic bins that entered the fit [-].
    note : str or None
        Why the default band was not the rule's (it was narrower than a factor 4 and was
        widened, or too short to fit): the text of the warning issued; ``None`` otherwise.
    """

    exponent: float
    stderr: float
    band: tuple[float, float]
    n_bins: int
    note: str | None = None


def power_spectrum(force: ArrayLike, dt: float, *, nperseg: int | None = None) -> Spectrum:
    """Welch estimate of the one-sided power spectral density of the mean-removed force.

    Parameters
    ----------
    force : (n,) array_like
        Drag force samples [N], uniformly spaced by ``dt``, finite, n >= 16.
    dt : float
        Sampling interval [s], > 0.
    nperseg : int, optional
        Welch segment length [samples], 16 <= nperseg <= n.  Default: the largest power of two
        not above n/8 (so at least 15 half-overlapping segments are averaged, a relative
        scatter of each PSD point of about 1/sqrt(15) ~ 25 %, and a resolution of 8/(n dt));
        series shorter than 2048 samples use min(n, 256).

    Returns
    -------
    Spectrum
        ``freq`` [Hz], ``psd`` [N^2/Hz], ``dt`` [s], ``nperseg``.

    Notes
    -----
    :func:`scipy.signal.welch` with a Hann window, 50 % overlap, each segment's mean removed
    (``detrend='constant'``, as the paper removes the mean force) and ``scaling='density'``,
    one-sided.  With this normalisation white noise of variance s^2 has the flat level
    2 s^2 dt and the PSD integrates to the variance (Parseval, the paper's Eq. 4).

    Examples
    --------
    White noise of variance 4 N^2 sampled at 1 kHz has the flat level 2 * 4 * 1e-3 N^2/Hz:

    >>> rng = np.random.default_rng(0)
    >>> spec = power_spectrum(rng.normal(0.0, 2.0, 2**16), 1e-3)
    >>> round(float(np.mean(spec.psd[1:-1])), 4)
    0.008
    """
    f = samples(force, "force", min_size=16)
    dt = positive(dt, "dt", "s")
    if nperseg is None:
        nperseg = min(f.size, 256) if f.size < 2048 else 2 ** int(np.log2(f.size / 8))
    require(
        isinstance(nperseg, (int, np.integer)) and 16 <= nperseg <= f.size,
        f"nperseg = {nperseg!r} must be an integer in [16, {f.size}] (the series length)",
    )
    freq, psd = signal.welch(
        f,
        fs=1.0 / dt,
        window="hann",
        nperseg=int(nperseg),
        detrend="constant",
        return_onesided=True,
        scaling="density",
    )
    return Spectrum(freq, psd, dt, int(nperseg))


def default_band(
    spectrum: Spectrum, corner: float | None = None, resonance: float | None = None
) -> tuple[float, float]:
    """Return the frequency band [Hz] :func:`spectral_exponent` fits when none is given.

    Parameters
    ----------
    spectrum : Spectrum
        The spectrum to be fitted.
    corner : float, optional
        Correlation time t_c [s] (e.g. from :func:`analysis.correlation.correlation_time`).
    resonance : float, optional
        Resonance f0 [Hz] of the force gauge (a DEM run stores it as ``gauge_resonance_hz``);
        the band ends at f0/3 if that is below Nyquist/4.

    Returns
    -------
    (fmin, fmax) : tuple of float
        Band [Hz], always with fmin < fmax; see :func:`spectral_exponent` for the rule.

    Warns
    -----
    RuntimeWarning
        When the rule leaves less than a factor 4 (or nothing) between its lower and upper
        limits; the message names both limits and what is fitted instead.

    Examples
    --------
    1000 samples at 1 ms (nperseg 256): the two octaves below Nyquist/4, from 8 Welch
    resolution steps.  8192 samples with t_c = 0.1 s: from 8 steps (above 4 corners, 6.4 Hz);
    a gauge resonating at 300 Hz moves the top to f0/3:

    >>> rng = np.random.default_rng(0)
    >>> [round(f, 2) for f in default_band(power_spectrum(rng.normal(size=1000), 1e-3))]
    [31.25, 125.0]
    >>> spec = power_spectrum(rng.normal(size=2**13), 1e-3)
    >>> [round(f, 2) for f in default_band(spec, 0.1)]
    [7.81, 125.0]
    >>> [round(f, 2) for f in default_band(spec, 0.1, resonance=300.0)]
    [7.81, 100.0]
    """
    band, note = _default_band(spectrum, corner, resonance)
    if note is not None:
        warnings.warn(note, RuntimeWarning, stacklevel=2)
    return band


def _default_band(
    spectrum: Spectrum, corner: float | None, resonance: float | None
) -> tuple[tuple[float, float], str | None]:
    """Return the default band [Hz] and, if the rule's band was widened, why (else None)."""
    top, upper = _band_top(spectrum.dt, resonance)
    fmin, lower = max(_band_starts(spectrum, corner, top))
    if fmin <= top / 4 * (1 + 1e-9):  # the resolution floor meets top/4 exactly (nperseg 256)
        return (float(fmin), float(top)), None
    return (float(top / 4), float(top)), _band_conflict(fmin, lower, top, upper)


def _band_top(dt: float, resonance: float | None) -> tuple[float, str]:
    """Upper end of the default band [Hz] and what sets it."""
    top, why = 0.125 / dt, "Nyquist/4"
    if resonance is not None and resonance / 3 < top:
        # The gauge's own response shapes the spectrum near f0: stay a factor 3 below it.
        top, why = resonance / 3, f"a third of the gauge resonance f0 = {resonance:.3g} Hz"
    return top, why


def _band_starts(spectrum: Spectrum, corner: float | None, top: float) -> list[tuple[float, str]]:
    """Lower limits of the default band [Hz], each with what sets it; the highest binds."""
    steps = 1.0 / (spectrum.nperseg * spectrum.dt)
    starts = [(FLOOR_STEPS * steps, f"{FLOOR_STEPS} Welch resolution steps")]
    if corner is None:
        starts.append((top / 10, "the top decade"))
    else:
        # 4 corners up, the Lorentzian's local slope is already -2 * 16/17 = -1.88.
        corner = positive(corner, "corner", "s")
        starts.append((4.0 / (2 * np.pi * corner), f"4 corners up (t_c = {corner:.3g} s)"))
    return starts


def _band_conflict(fmin: float, lower: str, top: float, upper: str) -> str:
    """Word the warning for a band that does not fit: both limits, in order, and the fix."""
    fix = (
        f"fitting {top / 4:.3g} .. {top:.3g} Hz instead, which may not be clear of the "
        "spectral corner or resolution"
    )
    if fmin < top:
        return (
            f"default spectral band {fmin:.3g} .. {top:.3g} Hz (from {lower} to {upper}) "
            f"is narrower than a factor 4; {fix}"
        )
    return (
        f"default spectral band is empty: its lower limit, {lower} = {fmin:.3g} Hz, is "
        f"not below its upper limit, {upper} = {top:.3g} Hz, so no band is left (let alone "
        f"one no narrower than a factor 4); {fix}"
    )


def spectral_exponent(
    spectrum: Spectrum,
    band: tuple[float, float] | None = None,
    *,
    corner: float | None = None,
    resonance: float | None = None,
) -> SpectralFit:
    """Log-log slope d ln P / d ln f of a spectrum over a band, on logarithmic bins.

    Parameters
    ----------
    spectrum : Spectrum
        Output of :func:`power_spectrum`.
    band : (float, float), optional
        (fmin, fmax) [Hz] with 0 < fmin < fmax <= Nyquist = 1/(2 dt).  Default (see below).
    corner : float, optional
        Correlation time t_c [s], > 0; moves the default band clear of the spectral corner
        f_c = 1/(2 pi t_c) of the Lorentzian 2 t_c / (1 + (2 pi f t_c)^2).  Ignored if
        ``band`` is given.
    resonance : float, optional
        Resonance f0 [Hz] of the force gauge; the default band ends at f0/3 or below.
        Ignored if ``band`` is given.

    Returns
    -------
    SpectralFit
        ``exponent`` [-], ``stderr`` [-], ``band`` [Hz], ``n_bins``.

    Raises
    ------
    InputError
        If ``band`` is out of range or holds fewer than 3 non-empty logarithmic bins.  When
        the *default* band holds fewer than 3 (series of a few dozen samples), a
        ``RuntimeWarning`` is issued instead and ``exponent`` and ``stderr`` are NaN.

    Notes
    -----
    Default band (:func:`default_band`): fmax = Nyquist/4 = 1/(8 dt), because closer to
    Nyquist the sampled spectrum is bent by aliasing and by the Welch window's leakage (a
    sampled random walk has P ~ 1/sin^2(pi f dt), whose local slope is already -1.90 at
    Nyquist/4), and at most f0/3 when the gauge resonance f0 is given.  fmin = 4 f_c =
    4/(2 pi t_c) when ``corner`` is given, else fmax/10 (the top decade); in both cases at
    least ``FLOOR_STEPS`` = 8 resolution steps 8/(nperseg dt).  If that band spans less than
    a factor 4, or fmin is not below fmax, the function warns and fits (fmax/4, fmax).

    The band is cut into ``BINS_PER_DECADE`` = 10 logarithmic bins per decade; in each
    non-empty bin the PSD is averaged (linearly, so the mean of the chi-square scatter is
    unbiased) and the frequency geometrically; the exponent is the least-squares slope
    (:func:`scipy.stats.linregress`) of ln P on ln f of the bin averages, each bin weighted
    equally so the many high-frequency points do not dominate.

    Examples
    --------
    A random walk (P ~ f^-2):

    >>> rng = np.random.default_rng(0)
    >>> fit = spectral_exponent(power_spectrum(np.cumsum(rng.normal(size=2**18)), 1.0))
    >>> bool(abs(fit.exponent + 2) < 0.1)
    True
    """
    f_nyq = 0.5 / spectrum.dt
    given, note = band is not None, None
    if not given:
        # one behaviour for every caller (summarize, the CLI, sweeps): warn, and record it
        band, note = _default_band(spectrum, corner, resonance)
        if note is not None:
            warnings.warn(note, RuntimeWarning, stacklevel=2)
    require(
        np.shape(band) == (2,) and 0 < band[0] < band[1] <= f_nyq * (1 + 1e-12),
        f"band = {band!r} must be (fmin, fmax) with 0 < fmin < fmax <= Nyquist = {f_nyq:g} Hz",
    )
    band = (float(band[0]), float(band[1]))
    lnf, lnp = _log_binned(spectrum, *band)
    if lnf.size < 3:
        message = (
            f"band = ({band[0]:g}, {band[1]:g}) Hz holds {lnf.size} non-empty log bins "
            "of the spectrum, needs at least 3"
        )
        require(not given, message + " (widen it)")
        # Default band on a very short series: no exponent, but no error for the pipeline.
        warnings.warn(message + "; exponent is NaN", RuntimeWarning, stacklevel=2)
        return SpectralFit(np.nan, np.nan, band, int(lnf.size), message + "; exponent is NaN")
    fit = _sps.linregress(lnf, lnp)
    return SpectralFit(float(fit.slope), float(fit.stderr), band, int(lnf.size), note)


def _log_binned(spectrum: Spectrum, fmin: float, fmax: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean ln f and ln(mean P) in the non-empty logarithmic bins of [fmin, fmax]."""
    n_bins = max(1, int(np.ceil(BINS_PER_DECADE * np.log10(fmax / fmin))))
    edges = np.geomspace(fmin, fmax, n_bins + 1)
    sel = (spectrum.freq >= fmin) & (spectrum.freq <= fmax) & (spectrum.freq > 0)
    which = np.clip(np.searchsorted(edges, spectrum.freq[sel], side="right") - 1, 0, n_bins - 1)
    counts = np.bincount(which, minlength=n_bins)
    keep = counts > 0
    mean_p = np.bincount(which, spectrum.psd[sel], minlength=n_bins)[keep] / counts[keep]
    mean_lnf = np.bincount(which, np.log(spectrum.freq[sel]), minlength=n_bins)[keep]
    return mean_lnf / counts[keep], np.log(mean_p)


def collapse_by_rate(spectrum: Spectrum, omega0: float) -> tuple[np.ndarray, np.ndarray]:
    """Rescale a spectrum by the drive rate: x = f/omega_0, y = omega_0 P (paper Fig. 6b).

    Parameters
    ----------
    spectrum : Spectrum
        ``freq`` [Hz], ``psd`` [N^2/Hz].
    omega0 : float
        Rotation rate of the medium (plate) [Hz], > 0.

    Returns
    -------
    x : (m,) ndarray
        Scaled frequency f/omega_0 [-] (frequency per revolution).
    y : (m,) ndarray
        Scaled power omega_0 P [N^2].

    Notes
    -----
    Equivalent to measuring time in revolutions of the plate; a rate-invariant signal
    F(omega_0 t) gives the same (x, y) curve at every omega_0.

    Examples
    --------
    >>> s = Spectrum(np.array([0.0, 1.0, 2.0]), np.array([0.0, 4.0, 1.0]), 0.25, 4)
    >>> [a.tolist() for a in collapse_by_rate(s, 0.5)]
    [[0.0, 2.0, 4.0], [0.0, 2.0, 0.5]]
    """
    omega0 = positive(omega0, "omega0", "Hz")
    return spectrum.freq / omega0, spectrum.psd * omega0


def collapse_by_amplitude(spectrum: Spectrum, mean_square: float) -> tuple[np.ndarray, np.ndarray]:
    """Rescale a spectrum by the mean square amplitude: y = P / <F^2> (paper Fig. 19b).

    Parameters
    ----------
    spectrum : Spectrum
        ``freq`` [Hz], ``psd`` [N^2/Hz].
    mean_square : float
        The scale factor <F^2> [N^2], > 0: :attr:`analysis.stats.Moments.mean_square` as in
        the paper, or the variance if a mean-free normalisation is wanted (then the collapsed
        spectrum integrates to exactly 1).

    Returns
    -------
    x : (m,) ndarray
        Frequency [Hz], unchanged.
    y : (m,) ndarray
        Scaled power P/<F^2> [1/Hz].

    Examples
    --------
    >>> s = Spectrum(np.array([0.0, 1.0]), np.array([2.0, 8.0]), 0.5, 2)
    >>> collapse_by_amplitude(s, 4.0)[1].tolist()
    [0.5, 2.0]
    """
    mean_square = positive(mean_square, "mean_square", "N^2")
    return spectrum.freq, spectrum.psd / mean_square
