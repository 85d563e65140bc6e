from pathlib import Path

import numpy as np

from analysis.series import GF
from experiments.comparison.run_points import RunPoint
from experiments.results.mu_scale import pair_ratios, section

GAMMAS = np.round(np.linspace(0.56, 0.80, 13), 3)


def sweep(name, mu, law, noise=0.05, seed=0):
    """Three packings per gamma (seeds 0..2); <F> = law(gamma) [gf] times the packing's own
    lognormal factor, the same factor in both sweeps (a paired design)."""
    rng = np.random.default_rng(seed)
    factor = np.exp(rng.normal(0, noise, (GAMMAS.size, 3)))
    out = []
    for k, g in enumerate(GAMMAS):
        for r in range(3):
            scene = {"disks": {"packing_fraction": float(g)}, "friction": {"substrate": mu}}
            record = {
                "scene": scene,
                "seed": r,
                "summary": {"mean": law(g) * GF * factor[k, r], "std": 1.0},
            }
            out.append(RunPoint(name, f"{name}{k}_{r}", "ok", record, Path("none.h5"), 0.0))
    return out


def law(g):
    return 2.0 + 400 * np.clip(g - 0.62, 0, None) ** 1.5


def test_a_pure_scale_factor_is_recovered_and_called_scale_only():
    # the repeat is the base times 0.8 on the same packings: every pair's ratio is 0.8 to
    # rounding, so the geometric mean must be 0.800 and the trend zero within 2 se
    base = sweep("packing", 0.39, law)
    repeat = sweep("packing_mu", 0.31, lambda g: 0.8 * law(g))
    g, ratio = pair_ratios(base, repeat)
    assert g.size == 39
    np.testing.assert_allclose(ratio, 0.8, rtol=1e-12)
    s = section(base + repeat)
    assert "ratio is 0.800" in s.body
    assert "force scale only" in s.body
    # p = ln 0.8 / ln(0.31/0.39) = 0.97: the power law through the ratio
    assert f"p = {np.log(0.8) / np.log(0.31 / 0.39):.2f}" in s.body
    assert s.figures[0][0] == "packing_mu"
    # the transition itself is judged once, over both sweeps, by the onset section
    assert not s.rows
    assert "one experiment" in s.body


def test_a_ratio_that_grows_with_gamma_is_called_a_change_of_shape():
    # ratio from 0.6 at gamma 0.56 to 1.0 at 0.80 (a slope d ln r / d gamma ~ 2.1) with 5 %
    # unpaired scatter: the trend is ~20 standard errors from zero
    base = sweep("packing", 0.39, law, seed=1)
    repeat = sweep("packing_mu", 0.31, lambda g: law(g) * (0.6 + 0.4 * (g - 0.56) / 0.24), seed=2)
    s = section(base + repeat)
    assert "changes the shape" in s.body


def test_without_the_repeat_the_section_says_not_measured():
    s = section(sweep("packing", 0.39, law))
    assert s.body.startswith("Not measured yet")
    assert not s.figures
