"""Calibration validated on the model itself: it must recover the parameters it was run with."""

import math

import numpy as np
import pytest

from analysis.errors import InputError
from spring_model.calibrate import calibrate
from spring_model.model import SpringModel, simulate
from spring_model.thresholds import Exponential, LogDecay, Uniform

SPEEDS = (5e-4, 1e-3, 2e-3)


def runs(law, f0, n=10, k0=1.0, cycles=3000, decay=None, speeds=SPEEDS):
    out = []
    for k, v in enumerate(speeds):
        m = SpringModel(n=n, k0=k0, v=float(v), f0=f0, thresholds=law, decay=decay)
        c = m.mean_interval()
        out.append(simulate(m, duration=cycles * c, sample_dt=c / 100, seed=k).series)
    return out


def within(est, err, truth, k=3.0):
    # k = 3 standard errors (batch means over 10 blocks): a false alarm ~0.3% per check
    return abs(est - truth) <= k * err


class TestRecovery:
    @pytest.mark.parametrize(
        "law, f0, family",
        [
            (Exponential(0.05), 0.01, "exponential"),
            (Uniform(0.03, 0.09), 0.01, "uniform"),
            (Exponential(0.3), 0.0, "exponential"),
        ],
    )
    def test_parameters_within_stated_errors(self, law, f0, family):
        n, k0 = 12, 0.8
        cal = calibrate(runs(law, f0, n=n, k0=k0))
        assert cal.law.startswith(family)
        # build-up rates are exactly n k0 v in the model: k_eff to rounding
        assert cal.k_eff == pytest.approx(n * k0, rel=1e-9)
        assert within(cal.n, cal.n_err, n)
        assert within(cal.f0, cal.f0_err, f0)
        assert within(cal.k0, cal.k0_err, k0)
        if family == "exponential":
            assert within(cal.law_params["mean"], cal.law_params_err["mean"], law.mean_excess)
        else:
            assert within(cal.law_params["lower"], cal.law_params_err["lower"], law.g0 - f0)
            assert within(cal.law_params["upper"], cal.law_params_err["upper"], law.g1 - f0)
        assert cal.t0 is None  # no rate dependence without decay

    def test_coarse_estimator(self):
        # The coarse estimator (mean, std, dx_c, k_eff) must also recover an exponential
        # model, within 3 stated standard errors.
        law, f0, n, k0 = Exponential(0.05), 0.01, 12, 0.8
        cal = calibrate(runs(law, f0, n=n, k0=k0), method="coarse")
        assert cal.method == "coarse"
        assert within(cal.n, cal.n_err, n)
        assert within(cal.f0, cal.f0_err, f0)
        assert within(cal.law_params["mean"], cal.law_params_err["mean"], 0.05)

    def test_auto_picks_moments_on_clean_series(self):
        assert calibrate(runs(Exponential(0.05), 0.0, cycles=500)).method == "moments"

    def test_decay_amplitude(self):
        # t0 enters only through A = 1/ln(1 + t0/tau1), so A is what the mean force's slope
        # in ln v identifies; with tau1 given, A must come back within 15% (the moment
        # estimators of n and f0 are biased by the decay itself, which this budget covers).
        decay = LogDecay(1e6, 1.0)
        series = runs(
            Exponential(0.5), 0.0, cycles=1000, decay=decay, speeds=np.logspace(-4, -2, 5)
        )
        cal = calibrate(series, tau1=1.0)
        assert cal.t0 is not None
        assert 1 / math.log1p(cal.t0) == pytest.approx(decay.amplitude, rel=0.15)


class TestBadInput:
    def test_speed_needed(self):
        s = runs(Exponential(0.05), 0.0, cycles=100, speeds=(1e-3,))[0]
        from analysis.series import ForceSeries

        with pytest.raises(InputError, match="speed"):
            calibrate([ForceSeries(s.time, s.force)])

    def test_blocks(self):
        with pytest.raises(InputError, match="blocks"):
            calibrate(runs(Exponential(0.05), 0.0, cycles=100, speeds=(1e-3,)), blocks=2)


def noisy_run(seed: int, noise: float = 2e-3):
    """One model run at one speed, read through a gauge with white noise [N]."""
    from analysis.series import ForceSeries

    model = SpringModel(n=10, k0=1.0, v=1e-3, thresholds=Exponential(0.05))
    cycle = model.mean_interval()
    s = simulate(model, duration=400 * cycle, sample_dt=cycle / 50, seed=seed).series
    rng = np.random.default_rng(100 + seed)
    return ForceSeries(s.time, s.force + rng.normal(0.0, noise, s.force.size), s.speed, "gauge")


class TestKEffError:
    def test_one_noisy_run_states_an_error_like_the_seed_to_seed_scatter(self):
        # Truth: the scatter of k_eff over independent runs.  Its estimate from 8 runs is
        # good to ~25 %, the bootstrap error measured at 0.9-1.04 of it: allow a factor 2.
        cals = [calibrate([noisy_run(seed)], method="coarse") for seed in range(8)]
        scatter = np.std([c.k_eff for c in cals], ddof=1)
        stated = np.mean([c.k_eff_err for c in cals])
        assert 0.5 < stated / scatter < 2, (stated, scatter)
        assert "bootstrap" in cals[0].notes["k_eff_err"]
        assert math.isnan(cals[0].chi2["exponential"]) and "no residual" in cals[0].notes["chi2"]

    def test_an_exact_run_at_one_speed_has_no_error(self):
        # every build-up of the model has the rate n k0 v exactly
        cal = calibrate(runs(Exponential(0.05), 0.0, cycles=500, speeds=(1e-3,)))
        assert cal.k_eff == pytest.approx(10.0, rel=1e-9) and cal.k_eff_err < 1e-9
