import re

import numpy as np
import pytest
from scipy import stats as sps

from analysis.errors import InputError
from analysis.spectra import (
    BINS_PER_DECADE,
    Spectrum,
    collapse_by_amplitude,
    collapse_by_rate,
    default_band,
    power_spectrum,
    spectral_exponent,
)


def _binned_slope(freq, psd, band):
    """Independent reference: the slope the documented binning gives on an exact spectrum."""
    edges = np.geomspace(*band, int(np.ceil(BINS_PER_DECADE * np.log10(band[1] / band[0]))) + 1)
    lnf, lnp = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (freq >= lo) & ((freq < hi) | (hi == edges[-1]) & (freq <= hi))
        if sel.any():
            lnf.append(np.mean(np.log(freq[sel])))
            lnp.append(np.log(np.mean(psd[sel])))
    return sps.linregress(lnf, lnp).slope


class TestPowerSpectrum:
    def test_white_noise_level(self, white):
        # Truth: white noise of variance s^2 has the one-sided level 2 s^2 dt.  The mean over
        # ~16000 Welch points, each scattering by 1/sqrt(15) ~ 26 %, is good to ~0.3 %
        # (neighbouring Hann bins are correlated); 2 % is a safe margin.
        dt, sd = 2e-3, 1.5
        spec = power_spectrum(white(2**18, sd, mean=7.0, seed=1), dt)
        assert np.mean(spec.psd[1:-1]) == pytest.approx(2 * sd**2 * dt, rel=0.02)
        # and the scatter of single points is the chi-square one of ~15 averaged segments
        rel = spec.psd[1:-1] / (2 * sd**2 * dt)
        assert np.std(rel) == pytest.approx(1 / np.sqrt(15), rel=0.15)

    def test_parseval(self, white):
        # Sum of the PSD times df is the variance (paper Eq. 4).  Per-segment mean removal
        # loses ~1/nperseg of it and the Hann-weighted variance estimate differs from np.var
        # by ~sqrt(2/n) ~ 0.3 %: 1 % tolerance.
        x = white(2**18, 3.0, mean=-2.0, seed=2)
        spec = power_spectrum(x, 0.01)
        assert np.sum(spec.psd) * spec.freq[1] == pytest.approx(np.var(x), rel=0.01)

    def test_ou_matches_discrete_lorentzian(self, ou, ar1_spectrum):
        # Wiener-Khinchin truth: the exact AR(1) spectrum.  Compared from a tenth of the
        # corner up to Nyquist: the mean ratio over ~30000 points has a statistical error of
        # ~0.15 %, the Hann kernel (width ~2/(nperseg dt) = 0.06 Hz, corner 0.32 Hz) biases it
        # far less; 1.5 %.  Log-binned ratios with >= 100 points each (scatter <= 2.6 %):
        # within 15 %, > 5 sigma.
        tau, dt = 0.5, 1e-3
        spec = power_spectrum(ou(2**20, tau, dt, var=2.0, seed=3), dt)
        band = (spec.freq >= 0.1 / (2 * np.pi * tau)) & (spec.freq > 0)
        ratio = spec.psd[band] / ar1_spectrum(spec.freq[band], tau, dt, var=2.0)
        assert np.mean(ratio) == pytest.approx(1.0, abs=0.015)
        edges = np.geomspace(spec.freq[band][0], spec.freq[-1], 40)
        idx = np.digitize(spec.freq[band], edges)
        binned = [ratio[idx == k].mean() for k in np.unique(idx) if np.sum(idx == k) >= 100]
        np.testing.assert_allclose(binned, 1.0, atol=0.15)

    def test_default_nperseg(self, white):
        assert power_spectrum(white(10_000), 1.0).nperseg == 1024  # 2^floor(log2(n/8))
        assert power_spectrum(white(1000), 1.0).nperseg == 256
        assert power_spectrum(white(100), 1.0).nperseg == 100

    def test_frequencies(self, white):
        spec = power_spectrum(white(4096), 0.5, nperseg=512)
        assert spec.freq[0] == 0 and spec.freq[-1] == pytest.approx(1.0)  # Nyquist 1/(2 dt)
        assert spec.freq[1] == pytest.approx(1 / (512 * 0.5))
        assert (spec.dt, spec.nperseg) == (0.5, 512)

    @pytest.mark.parametrize(
        "kw, match",
        [
            ({"nperseg": 8}, "nperseg = 8"),
            ({"nperseg": 5000}, "nperseg = 5000"),
            ({"dt": 0.0}, "dt = 0.0"),
            ({"dt": np.nan}, "dt = nan"),
        ],
    )
    def test_bad_parameters(self, white, kw, match):
        with pytest.raises(InputError, match=match):
            power_spectrum(white(4096), **{"dt": 1.0, **kw})

    def test_bad_series(self):
        with pytest.raises(InputError, match="force has 1 non-finite"):
            power_spectrum(np.r_[np.zeros(100), np.nan], 1.0)
        with pytest.raises(InputError, match="needs at least 16"):
            power_spectrum(np.zeros(10), 1.0)


class TestDefaultBand:
    def test_rules(self, white):
        spec = power_spectrum(white(2**16), 1e-3)
        nyq = 500.0
        assert default_band(spec) == pytest.approx((nyq / 40, nyq / 4))
        assert default_band(spec, 0.1) == pytest.approx((4 / (2 * np.pi * 0.1), nyq / 4))

    def test_resolution_floor(self, white):
        # with nperseg = 64, 10 df = 10/(64 dt) is above fmax/10
        spec = power_spectrum(white(1024), 1.0, nperseg=64)
        with pytest.warns(RuntimeWarning, match="narrower than a factor 4"):
            assert default_band(spec) == pytest.approx((0.125 / 4, 0.125))

    def test_fallback_when_corner_near_nyquist(self, white):
        spec = power_spectrum(white(2**16), 1.0)
        with pytest.warns(RuntimeWarning, match="may not be clear of the spectral corner"):
            assert default_band(spec, 3.0) == pytest.approx((0.125 / 4, 0.125))

    @pytest.mark.parametrize(
        "dt, t_c",
        [
            (0.1, 4 / (2 * np.pi * 2.59e3)),  # was "2.59e+03 .. 1.25 Hz": t_c far below dt
            (0.01, 4 / (2 * np.pi * 16.9)),  # was "16.9 .. 12.5 Hz": 4 corners above Nyquist/4
        ],
    )
    def test_a_corner_above_the_top_never_gives_a_reversed_band(self, white, dt, t_c):
        spec = power_spectrum(white(4096), dt)
        with pytest.warns(RuntimeWarning, match="is not below its upper limit") as record:
            lo, hi = default_band(spec, t_c)
        assert (lo, hi) == pytest.approx((0.125 / dt / 4, 0.125 / dt)) and lo < hi
        message = str(record[0].message)
        assert "4 corners up" in message and "Nyquist/4" in message
        for a, b in re.findall(r"([\d.e+-]+) \.\. ([\d.e+-]+) Hz", message):
            assert float(a) < float(b), message

    def test_short_series_fit_two_octaves_without_a_warning(self, white, recwarn):
        # the default nperseg = 256 of a series shorter than 4096 samples used to put the
        # resolution floor (then 10 steps) above Nyquist/16: every short series warned
        spec = power_spectrum(white(1179), 0.008)
        assert spec.nperseg == 256
        assert default_band(spec) == pytest.approx((0.125 / 0.008 / 4, 0.125 / 0.008))
        assert not recwarn.list

    def test_the_band_ends_a_factor_3_below_the_gauge_resonance(self, white, recwarn):
        spec = power_spectrum(white(2**16), 1e-3)
        assert default_band(spec, resonance=60.0) == pytest.approx((2.0, 20.0))
        assert default_band(spec, 0.5, resonance=60.0) == pytest.approx((4 / np.pi, 20.0))
        assert default_band(spec, resonance=1e4) == pytest.approx((12.5, 125.0))  # above
        fit = spectral_exponent(spec, resonance=60.0)
        assert fit.band[1] == pytest.approx(20.0)
        assert not recwarn.list

    def test_the_demo_dem_run_gets_a_proper_band(self, ou, recwarn):
        # dragcell demo's DEM run: 1572 samples every 6 ms, t_c ~ 0.16 s, a 71 Hz gauge
        spec = power_spectrum(ou(1572, 0.16, 0.006, seed=3), 0.006)
        lo, hi = default_band(spec, 0.16, resonance=71.4)
        assert hi == pytest.approx(0.125 / 0.006) and hi / lo == pytest.approx(4.0)
        assert not recwarn.list

    def test_a_gauge_below_the_resolution_says_so(self, white):
        spec = power_spectrum(white(2**12), 1e-3)  # 8 steps = 15.6 Hz
        with pytest.warns(RuntimeWarning, match="gauge resonance f0 = 30 Hz"):
            lo, hi = default_band(spec, resonance=30.0)
        assert (lo, hi) == pytest.approx((2.5, 10.0))

    def test_bad_corner(self, white):
        with pytest.raises(InputError, match="corner = -1"):
            default_band(power_spectrum(white(4096), 1.0), -1.0)


class TestSpectralExponent:
    def test_white_noise_is_flat(self, white):
        # Truth 0; binned-point scatter gives stderr ~0.01, allow 4 stderr + 0.01.
        fit = spectral_exponent(power_spectrum(white(2**18, seed=4), 1.0))
        assert abs(fit.exponent) < 4 * fit.stderr + 0.01

    def test_random_walk(self, random_walk):
        # Truth: a sampled random walk has P ~ 1/sin^2(pi f dt), whose slope on the default
        # bins (the top decade below Nyquist/4) is computed exactly by the reference; ~ -1.97.
        spec = power_spectrum(random_walk(2**20, seed=5), 1.0)
        fit = spectral_exponent(spec)
        f = spec.freq[1:]
        exact = _binned_slope(f, 1 / np.sin(np.pi * f) ** 2, fit.band)
        assert exact == pytest.approx(-2.0, abs=0.05)
        assert fit.exponent == pytest.approx(exact, abs=max(4 * fit.stderr, 0.02))
        assert fit.band == pytest.approx((0.125 / 10, 0.125))

    def test_ou_above_corner(self, ou, ar1_spectrum):
        # Truth: the exact AR(1) spectrum fitted on the same bins (-1.987 here); the band
        # starts at 4 corners.  Scatter between seeds was ~0.006 ~ stderr: allow 4 stderr.
        tau, dt = 0.5, 1e-3
        spec = power_spectrum(ou(2**20, tau, dt, seed=6), dt)
        fit = spectral_exponent(spec, corner=tau)
        assert fit.band[0] == pytest.approx(4 / (2 * np.pi * tau))
        assert fit.band[1] == pytest.approx(125.0)
        f = spec.freq[1:]
        exact = _binned_slope(f, ar1_spectrum(f, tau, dt), fit.band)
        assert exact == pytest.approx(-2.0, abs=0.03)
        assert fit.exponent == pytest.approx(exact, abs=max(4 * fit.stderr, 0.02))

    def test_explicit_band_power_law(self):
        # A noiseless f^-1.5 spectrum: exact recovery and the band echoed back.
        f = np.linspace(0, 50, 5001)
        psd = np.r_[0.0, f[1:] ** -1.5]
        fit = spectral_exponent(Spectrum(f, psd, 0.01, 10000), band=(0.5, 40.0))
        assert fit.exponent == pytest.approx(-1.5, abs=1e-3)
        assert fit.band == (0.5, 40.0) and fit.n_bins == 20

    @pytest.mark.parametrize(
        "band", [(10.0, 1.0), (0.0, 1.0), (1.0, 1e4), (1.0,), 5.0, (np.nan, 2.0)]
    )
    def test_bad_band(self, white, band):
        spec = power_spectrum(white(4096), 1e-3)
        with pytest.raises(InputError, match="band = "):
            spectral_exponent(spec, band)

    def test_band_too_narrow_for_data(self, white):
        spec = power_spectrum(white(4096), 1e-3, nperseg=64)  # df = 15.6 Hz
        with pytest.raises(InputError, match="needs at least 3"):
            spectral_exponent(spec, (100.0, 130.0))

    def test_default_band_on_tiny_series_gives_nan(self, white):
        spec = power_spectrum(white(16), 1.0)  # 9 frequencies, 2 of them in the fallback band
        with pytest.warns(RuntimeWarning) as record:
            fit = spectral_exponent(spec)
        assert any("exponent is NaN" in str(w.message) for w in record)
        assert np.isnan(fit.exponent) and np.isnan(fit.stderr)


class TestCollapseByRate:
    def test_rate_invariant_signal_collapses(self, ou):
        # A signal that depends on time only through omega0 t: the same OU sample path read
        # at two rates, i.e. dt scaled by 1/omega0.  The collapse makes the two identical.
        x = ou(2**14, 10.0, 1.0, seed=7)
        a, b = power_spectrum(x, 1.0 / 2e-4), power_spectrum(x, 1.0 / 5e-4)
        xa, ya = collapse_by_rate(a, 2e-4)
        xb, yb = collapse_by_rate(b, 5e-4)
        np.testing.assert_allclose(xa, xb, rtol=1e-12)
        np.testing.assert_allclose(ya, yb, rtol=1e-10)

    def test_bad_rate(self, white):
        with pytest.raises(InputError, match="omega0 = 0"):
            collapse_by_rate(power_spectrum(white(256), 1.0), 0)


class TestCollapseByAmplitude:
    def test_scaled_copies_collapse(self, ou):
        # Spectra of a*x at different amplitudes a coincide once divided by <F^2> (Fig. 19b).
        x = ou(2**14, 5.0, 1.0, mean=3.0, seed=8)
        out = []
        for a in (1.0, 7.0):
            spec = power_spectrum(a * x, 1.0)
            out.append(collapse_by_amplitude(spec, np.mean((a * x) ** 2))[1])
        np.testing.assert_allclose(out[0], out[1], rtol=1e-10)

    def test_variance_normalisation_integrates_to_one(self, white):
        x = white(2**16, 2.0, seed=9)
        f, y = collapse_by_amplitude(power_spectrum(x, 0.1), np.var(x))
        assert np.sum(y) * f[1] == pytest.approx(1.0, rel=0.01)  # Parseval, as above

    def test_bad_scale(self, white):
        with pytest.raises(InputError, match="mean_square = -1"):
            collapse_by_amplitude(power_spectrum(white(256), 1.0), -1.0)
