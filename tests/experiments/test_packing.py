from pathlib import Path

import numpy as np
import pytest

from analysis.series import GF
from experiments.comparison.run_points import RunPoint
from experiments.results import friction, packing
from experiments.results.onset import PAPER_FLOOR_GF

GAMMAS = np.round(np.linspace(0.56, 0.80, 13), 3)


def point(sweep, i, scene, mean, std=None):
    record = {"scene": scene, "seed": i % 3, "summary": {"mean": mean, "std": std or mean / 2}}
    return RunPoint(sweep, f"p{i}", "ok", record, Path("none.h5"), 0.0)


def packing_points(law, noise=0.03, seed=0):
    """Three replicas per gamma, each <F> = law(gamma) [gf] times a lognormal scatter."""
    rng = np.random.default_rng(seed)
    return [
        point(
            "packing",
            3 * k + r,
            {"disks": {"packing_fraction": float(g)}},
            law(g) * GF * float(np.exp(rng.normal(0, noise))),
        )
        for k, g in enumerate(GAMMAS)
        for r in range(3)
    ]


def paper_law(g):
    # the paper's Eq. 3 shape at its reference rate: linear from ~0 to F_c below gamma_c, then
    # F_c + d r^1.529 above (F in gf, F_c = 2.46 gf)
    r = (g - 0.645) / 0.645
    return np.where(
        g < 0.645,
        0.3 + (PAPER_FLOOR_GF - 0.3) * (g - 0.56) / 0.085,
        PAPER_FLOOR_GF * (1 + 174.91 / 2.502 * np.clip(r, 0, None) ** 1.529),
    )


def rows(section):
    return {r.quantity: r for r in section.rows}


def test_the_packing_section_describes_and_leaves_the_verdicts_to_the_onset_section():
    sec = packing.section(packing_points(paper_law))
    assert not sec.rows and not sec.figures
    assert "| 0.645 |" not in sec.body and "| 0.56 | 3 |" in sec.body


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
