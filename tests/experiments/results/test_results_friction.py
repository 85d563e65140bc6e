"""The plate-friction fit and its section, the run-length refit on ramps included."""

import re
from pathlib import Path

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.runfile import write_series
from analysis.series import GF, ForceSeries
from experiments.comparison.run_points import RunPoint
from experiments.results import friction
from experiments.results.friction import PAPER_REFERENCE_GF, fit_plate_friction, run_length_text
from experiments.results.onset import PAPER_FLOOR_GF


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


def point(sweep, i, scene, mean, std=None):
    record = {"scene": scene, "seed": i % 3, "summary": {"mean": mean, "std": std or mean / 2}}
    return RunPoint(sweep, f"p{i}", "ok", record, Path("none.h5"), 0.0)


def test_the_friction_section_recovers_a_known_mu_b():
    # packing s gives <F> = 13.8 gf (mu_b / 0.42) c_s, c_s = 0.9, 1.0, 1.1: a power law, so the
    # log-log interpolation is exact and packing s crosses at 0.42 / c_s; the mean of the
    # three is 0.42 (1/0.9 + 1 + 1/1.1) / 3 = 0.4228
    scale = (0.9, 1.0, 1.1)
    pts = [
        point(
            "friction", 4 * s + k, {"friction": {"substrate": mu}}, 13.8 * GF * mu / 0.42 * scale[s]
        )
        for s in range(3)
        for k, mu in enumerate((0.3, 0.4, 0.5, 0.6))
    ]
    for k, p in enumerate(pts):
        p.record["seed"] = k // 4
    sec = friction.section(pts)
    assert "**mu_b = 0.423," in sec.body
    assert "Per packing: 0.467, 0.420, 0.382" in sec.body


def test_the_drawn_paper_law_is_eq3_at_its_ends():
    from experiments.results.friction import PAPER_REFERENCE_GF, paper_eq3_gf

    # Eq. 3 at r = 0 is the floor F_c, and at gamma = 0.754 the reference force of the mu_b fit
    assert paper_eq3_gf(0.645) == pytest.approx(PAPER_FLOOR_GF, rel=1e-12)
    assert paper_eq3_gf(0.754) == pytest.approx(PAPER_REFERENCE_GF, rel=1e-12)


SPEED, DT, DURATION = 0.01, 0.1, 40.0  # m/s, s, s: 0.40 m of drive, 400 samples


def ramp_point(tmp: Path, name: str, scale: float, scene: dict, seed: int) -> RunPoint:
    """A run whose force ramps linearly from 0.8 to 1.2 times ``scale`` [N] over the drive."""
    t = np.arange(0, DURATION, DT)
    f = scale * (0.8 + 0.4 * t / DURATION)
    path = write_series(tmp / f"{name}.h5", ForceSeries(t, f, speed=SPEED, source="test"))
    record = {"scene": scene, "seed": seed, "summary": {"mean": float(f.mean())}}
    return RunPoint("friction", name, "ok", record, path, 0.0)


def test_a_ramp_gives_its_analytic_window_thirds_and_refit(tmp_path):
    # <F> = A mu_b ramped 0.8 -> 1.2 over 0.40 m.  Over the first 0.14 m (35 % of the run) the
    # ramp averages 0.8 + 0.4 * 0.175 = 0.87 of the whole; the thirds average 0.8667, 1.0000,
    # 1.1333.  Whole-run means cross the target at mu_b = 0.35 (A = target / 0.35); the
    # window's means cross where 0.87 A mu = A 0.35, at mu_b = 0.35 / 0.87 = 0.4023 (a power
    # law with exponent 1 is interpolated exactly in log-log).  Tolerances: sampling (400
    # samples, the window is 140 of them) shifts the window mean by < 1e-3.
    from analysis.series import GF
    from experiments.results.friction import PAPER_REFERENCE_GF

    amp = PAPER_REFERENCE_GF * GF / 0.35
    mus = (0.3, 0.35, 0.4, 0.45)
    done = [
        ramp_point(tmp_path, f"m{m}_s{s}", amp * m, {"friction": {"substrate": m}}, s)
        for m in mus
        for s in (1, 2)
    ]
    mu = np.array([p.scene.friction.substrate for p in done])
    seeds = np.array([p.record["seed"] for p in done])
    text = run_length_text(done, mu, seeds)
    assert "<F> is 0.87" in text
    thirds = re.search(r"thirds of the run: ([^;]*) of the whole", text).group(1)
    values = [float(v.split(" ± ")[0]) for v in thirds.split(", ")]
    # 400 samples split 134/133/133: each third's mean moves by < 0.4 / 400 = 1e-3 per sample
    # of imbalance, so 2e-3 covers it
    np.testing.assert_allclose(values, [0.8 + 0.4 / 6, 1.0, 1.2 - 0.4 / 6], atol=2e-3)
    assert "still changing" in text
    assert "mu_b = 0.40" in text  # 0.4023 to the page's three digits: 0.402 or 0.403
