import numpy as np
import pytest

from analysis.compare import compare, log_spectral_distance
from analysis.correlation import autocorrelation, correlation_time
from spring_model.model import SpringModel, simulate
from spring_model.thresholds import Exponential, Uniform


def series(law, v, seed, cycles=2000):
    m = SpringModel(n=10, k0=1.0, v=v, thresholds=law)
    c = m.mean_interval()
    return simulate(m, duration=cycles * c, sample_dt=c / 50, seed=seed).series


class TestCompare:
    def test_identical_series(self):
        s = series(Exponential(0.05), 1e-3, 0)
        res = compare(s, s)
        assert res.ks_force == 0 and res.log_spectral_distance == pytest.approx(0, abs=1e-12)
        assert res.t_c_ratio == 1 and res.dx_c_ratio == 1

    def test_rate_invariance_of_the_model(self):
        # The model without decay depends on displacement only: at 4x the speed (same samples
        # per cycle, other seed) every shape distance is statistical.  Tolerances: KS for
        # ~2e4 effectively independent samples is ~0.01-0.02; the spectral distance between
        # independent runs measured over 12 seed pairs had mean 0.082 and max 0.114 decades
        # (low-frequency bins hold few Welch points), so 0.16 is twice its mean.
        a, b = series(Exponential(0.05), 5e-4, 1), series(Exponential(0.05), 2e-3, 2)
        res = compare(a, b)
        assert res.ks_force < 0.03
        assert res.log_spectral_distance < 0.16
        # t_c ratios within 3 combined standard errors of the fits
        fits = [correlation_time(autocorrelation(s.force, s.dt)) for s in (a, b)]
        rel = 3 * np.hypot(*(f.stderr / f.t_c for f in fits))
        assert res.dx_c_ratio == pytest.approx(1.0, rel=rel)
        assert res.t_c_ratio == pytest.approx(4.0, rel=rel)

    def test_detects_a_different_threshold_law(self):
        # Uniform and exponential thresholds give visibly different P(F/<F>) (paper Fig. 22b
        # vs d): the distance must exceed the statistical level of the previous test by far.
        a = series(Exponential(0.05), 1e-3, 1)
        b = series(Uniform(0.02, 0.08), 1e-3, 2)
        assert compare(a, b).ks_force > 0.1

    def test_detects_a_different_spectrum(self):
        # A near-sawtooth (narrow thresholds, spectral lines) against exponential thresholds:
        # far beyond the 0.16-decade statistical level above.
        a = series(Exponential(0.05), 1e-3, 1)
        b = series(Uniform(0.049, 0.051), 1e-3, 2)
        assert log_spectral_distance(a, b) > 0.3

    def test_speed_required_for_spectra(self):
        from analysis.errors import InputError
        from analysis.series import ForceSeries

        s = series(Exponential(0.05), 1e-3, 0)
        with pytest.raises(InputError, match="speed"):
            log_spectral_distance(ForceSeries(s.time, s.force), s)
        assert np.isnan(compare(ForceSeries(s.time, s.force), s).log_spectral_distance)


class TestComparisonFigure:
    def test_every_panel_has_a_title_and_p_reads_as_a_density_of_f_over_mean(self):
        from analysis.compare import comparison_figure

        a, b = series(Exponential(0.05), 1e-3, 0, 300), series(Uniform(0.02, 0.08), 1e-3, 1, 300)
        axes = comparison_figure(a, b, ("a.h5", "b.h5")).axes
        titles = [ax.get_title() for ax in axes]
        assert len(titles) == 4 and all(titles) and len(set(titles)) == 4
        assert "distribution" in titles[0] and "spectrum" in titles[1]
        assert axes[0].get_ylabel() == r"$P(F/\langle F\rangle)$"
        assert not any(r"P\,\langle" in ax.get_ylabel() for ax in axes)


class TestReplicaVerdict:
    def test_one_more_replica_passes_a_different_model_fails(self):
        # four replicas of one model condition and six further runs of the same model: the
        # model series are exchangeable with the replicas, so each permutation test fails
        # with probability alpha = 0.05/7 (fixed seeds: this draw passes).  The same model
        # with thresholds twice as large in the mean differs in <F> by ln 2 = 0.69 against a
        # replica scatter of a few %: its T is the largest of all C(10, 4) = 210
        # relabellings, p = 1/210 < alpha (with fewer series p could not reach alpha).
        from analysis.compare import replica_verdict

        reps = [series(Exponential(0.05), 1e-3, s, cycles=200) for s in range(4)]
        same = [series(Exponential(0.05), 1e-3, s, cycles=200) for s in range(10, 16)]
        v = replica_verdict(reps, same)
        assert v.reproduces is True, v.passed
        assert all(0.0 <= r <= 1.0 for r in v.rank.values())
        other = [series(Exponential(0.1), 1e-3, s, cycles=200) for s in range(10, 16)]
        w = replica_verdict(reps, other)
        assert w.pvalue["|ln <F> ratio|"] == pytest.approx(1 / 210)
        assert w.passed["|ln <F> ratio|"] is False and w.reproduces is False
        assert w.to_dict()["distances"]["|ln <F> ratio|"]["model_median"] == pytest.approx(
            np.log(2), rel=0.1
        )
