import numpy as np
import pytest

from analysis.errors import InputError
from experiments.results.friction import PAPER_REFERENCE_GF, fit_plate_friction


def test_the_paper_reference_force_is_its_eq3_at_the_reference_point():
    # Eq. 3 at gamma = 0.754 (r = 0.169), omega = 5e-4: (14.26)(14.05)/14.51 = 13.8 gf, the
    # value the issue and the paper's Fig. 16 quote
    assert PAPER_REFERENCE_GF == pytest.approx(13.80, abs=0.005)


def test_an_exact_power_law_is_inverted_exactly_and_its_exponent_found():
    # ln F is linear in ln mu for a power law, so the interpolation is exact (to rounding)
    mu = np.repeat([0.3, 0.4, 0.5, 0.6], 3)
    scale = np.tile([0.8, 1.0, 1.2], 4)
    force = 0.1 * scale * (mu / 0.3) ** 1.3
    fit = fit_plate_friction(mu, force, np.tile([7, 8, 9], 4), 0.135)
    truth = 0.3 * (1.35 / scale[:3]) ** (1 / 1.3)
    assert fit.per_packing == pytest.approx(truth, rel=1e-12)
    assert fit.mu_b == pytest.approx(truth.mean(), rel=1e-12)
    assert fit.exponent == pytest.approx(1.3, rel=1e-12)
    assert not fit.extrapolated and fit.n_packings == 3


def test_a_crossing_outside_the_scan_is_flagged_as_extrapolated():
    mu = np.repeat([0.3, 0.4], 2)
    fit = fit_plate_friction(mu, 0.1 * mu / 0.3 * np.tile([1.0, 1.1], 2), np.tile([1, 2], 2), 0.3)
    assert fit.extrapolated and fit.mu_b > 0.4


def test_the_interval_covers_the_truth_at_its_nominal_rate():
    # three packings with a 15 % packing-to-packing scatter and a 10 % run noise, 400 scans:
    # a 95 % t interval must cover the true crossing in 95 +- 2.2 % (binomial sd, n = 400);
    # the mean of three crossings is slightly biased (a curved inverse), so >= 88 % is asked,
    # three sd below nominal
    rng = np.random.default_rng(4)
    mu = np.repeat([0.3, 0.4, 0.5, 0.6], 3)
    packing = np.tile([0, 1, 2], 4)
    truth = 0.3 * 1.35 ** (1 / 1.3)  # the typical packing (scale 1) crosses 0.135 N here
    covered = 0
    for _ in range(400):
        scale = np.exp(rng.normal(0, 0.15, 3))[packing]
        force = 0.1 * scale * (mu / 0.3) ** 1.3 * np.exp(rng.normal(0, 0.1, mu.size))
        fit = fit_plate_friction(mu, force, packing, 0.135)
        covered += fit.ci[0] <= truth <= fit.ci[1]
    assert covered / 400 >= 0.88


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(mu=[0.3, 0.4], force=[0.1, 0.2], packing=[1, 1]), "at least 2 packings"),
        (dict(mu=[0.3, 0.3, 0.3, 0.4], force=[0.1] * 4, packing=[1, 1, 2, 2]), "fewer than 2 mu_b"),
        (
            dict(mu=[0.3, 0.4, 0.3, 0.4], force=[0.1, -0.1, 0.1, 0.2], packing=[1, 1, 2, 2]),
            "force must be finite and > 0",
        ),
    ],
)
def test_bad_scans_fail_in_one_line(kwargs, match):
    with pytest.raises(InputError, match=match):
        fit_plate_friction(kwargs["mu"], kwargs["force"], kwargs["packing"], 0.135)
