"""The onset section of the results page on sweeps with a known law, seeds shared across gamma."""

from pathlib import Path

import numpy as np

from analysis.laws import Interval
from analysis.series import GF
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import Verdict
from experiments.results.onset import (
    PAPER_FLOOR_GF,
    judge,
    onset_section,
    reference,
    runs_of,
    section,
)

GAMMAS = np.round(np.concatenate([np.arange(0.50, 0.70, 0.01), np.arange(0.70, 0.785, 0.02)]), 3)
SEEDS = 5


def points(law, gammas=GAMMAS, noise=0.05, seed_sd=0.12, rng_seed=0, mu=0.34, sweep="packing_mu"):
    """SEEDS packings per gamma: <F> = law(gamma) [gf] x the seed's factor x its own scatter."""
    rng = np.random.default_rng(rng_seed)
    seed_factor = np.exp(seed_sd * rng.standard_normal(SEEDS))
    out = []
    for k, g in enumerate(gammas):
        for s in range(SEEDS):
            scene = {"disks": {"packing_fraction": float(g)}, "friction": {"substrate": mu}}
            mean = law(g) * GF * seed_factor[s] * np.exp(noise * rng.standard_normal())
            record = {"scene": scene, "seed": 1000 + s, "summary": {"mean": mean, "std": 1.0}}
            out.append(RunPoint(sweep, f"g{k}_r{s}", "ok", record, Path("none.h5"), 0.0))
    return out


def paper_law(g):
    # the paper's shape: linear from 0.3 gf at 0.50 to F_c = 2.46 gf at 0.645, then
    # F_c + d r^1.53 above (Eq. 3's amplitude), in gf
    r = (g - 0.645) / 0.645
    return np.where(
        g < 0.645,
        0.3 + (PAPER_FLOOR_GF - 0.3) * (g - 0.50) / 0.145,
        PAPER_FLOOR_GF * (1 + 174.91 / 2.502 * np.clip(r, 0, None) ** 1.529),
    )


#: The smallest seed bootstrap the analysis allows: the verdict logic under test is the same
#: as with the page's 200 resamples, which cost ~5x more (~18 CPU-s an analysis).
QUICK = 40


def quick(pts):
    """The section as the page builds it (:func:`section`, the refits included), with the
    smallest bootstrap; :func:`reference` with the same ``n_boot`` reuses its analysis."""
    return section(pts, n_boot=QUICK)


def rows(sec):
    return {r.quantity: r for r in sec.rows}


def test_the_paper_law_is_found_with_gamma_c_beta_and_a_floor_below_it():
    # 5 seeds x 25 gamma with 5 % packing scatter: gamma_c's profile interval is ~0.01 wide
    # and must hold 0.645; below it the forces (0.3 .. 2.46 gf) lie under the paper's floor
    pts = points(paper_law)
    sec = quick(pts)
    r = rows(sec)
    assert r["critical packing fraction γ_c"].verdict == "agree"
    assert r["exponent β of <F> ~ (γ − γ_c)^β"].verdict == "agree"
    assert r["form of <F>(γ)"].verdict == "agree"
    assert r["<F> close to zero below γ_c"].verdict == "agree"
    assert sec.figures[0][0] == "onset"
    # the headline is the full range's fit and names the robust verdict the claims give
    assert "**Full range (0.5-0.78): transition**" in sec.body
    assert "read the form as **agree**" in sec.body
    # every fit range states the onset over the laws it cannot choose between; each such
    # union holds the truth (each law's set covers at 95 %, their union at least as often)
    table = [line for line in sec.body.splitlines() if line.startswith("| 0.5")]
    assert len(table) >= 2 and "laws within 2 AICc" in sec.body
    for line in table:
        tied = line.split("|")[6].strip()  # "0.646 [0.640, 0.651] (laws...)"
        lo, hi = map(float, tied.split("[")[1].split("]")[0].split(","))
        assert lo <= 0.645 <= hi, line
    # the page's other claims take r from the same analysis (reused, not refitted): gamma_c
    # within the profile interval's ~0.01 of the truth, beta's interval over 1.53
    ref = reference(pts, n_boot=QUICK)
    assert ref.problem == "" and abs(ref.gamma_c - 0.645) < 0.015
    assert ref.beta_ci[0] <= 1.53 <= ref.beta_ci[1]


def test_a_force_far_above_the_floor_below_gamma_c_is_not_close_to_zero():
    sec = quick(points(lambda g: paper_law(g) + 5.0))
    assert rows(sec)["<F> close to zero below γ_c"].verdict == "disagree"


def test_a_smooth_law_is_no_transition_and_never_agrees():
    sec = quick(points(lambda g: 0.5 * np.exp(12 * (g - 0.5))))
    r = rows(sec)
    assert r["critical packing fraction γ_c"].verdict != "agree"
    assert r["form of <F>(γ)"].verdict != "agree"
    fig = sec.figures[0][1]
    assert any("γ_c" in t.get_text() for ax in fig.axes for t in ax.texts)


def test_an_onset_below_the_grid_is_a_bound():
    # the law's onset at 0.45, the grid from 0.56: the table says "<= x", never a point
    law = lambda g: 0.2 + 60 * np.clip(g - 0.45, 0, None) ** 1.5  # noqa: E731
    sec = quick(points(law, gammas=np.round(np.arange(0.56, 0.785, 0.02), 3)))
    gc = rows(sec)["critical packing fraction γ_c"]
    assert gc.dem.startswith("<= ")
    assert gc.verdict != "agree"
    # the seed bootstrap piles at the edge too: a bound from above, never [0.56.., x]
    assert "Seed bootstrap: gamma_c <= " in sec.body and "one-sided" in sec.body
    # only packing_mu is in this page's runs: the section names the packing sweeps it lacks
    # and points to the analysis over every committed table
    assert "`packing`, `packing_onset`, `packing_onset_topup` ran too" in sec.body
    assert "`onset.md`" in sec.body


def test_two_frictions_are_one_experiment_and_the_jam_is_its_own_row():
    # the same packings at mu_b 0.39 carry <F> x 1.12 (the DEM's measured ratio); the factor
    # is estimated inside packings to rounding, and the 0.80 runs (2x the law) get their row
    base = points(paper_law, mu=0.34, sweep="packing_mu")
    other = points(lambda g: 1.12 * paper_law(g), mu=0.39, sweep="packing")
    jam = points(lambda g: 2 * paper_law(g), gammas=np.array([0.8]), sweep="packing_onset")
    runs = runs_of(base + other + jam)
    assert runs.n == 2 * GAMMAS.size * SEEDS + SEEDS
    sec = onset_section(runs, n_boot=0)
    assert "+0.113" in sec.body  # ln 1.12 = 0.1133, recovered from the pairs
    jam_row = rows(sec)["<F> above the paper's range (γ = 0.80)"]
    assert jam_row.dem.startswith("2.")  # ratio ~2 to the law's extrapolation


def test_too_few_packing_fractions_are_not_measured():
    sec = section(points(paper_law, gammas=np.array([0.6, 0.65, 0.7])))
    assert {r.verdict for r in sec.rows} == {"not measured"}


def test_a_sweep_still_running_is_called_interim(tmp_path):
    # a committed summary table with its last run marked pending: the runs read are the
    # finished ones, and the section says how many of the declared ones that is
    from experiments.results.onset import read_runs

    src = Path(__file__).resolve().parents[3] / "docs" / "results" / "packing-summary.csv"
    lines = src.read_text().splitlines()
    header = lines[0].split(",")
    last = lines[-1].split(",")
    last[header.index("status")] = "pending"
    table = tmp_path / "partial-summary.csv"
    table.write_text("\n".join([*lines[:-1], ",".join(last)]) + "\n")
    runs = read_runs([table])
    assert runs.declared == {"partial": len(lines) - 1} and runs.n == len(lines) - 2
    body = onset_section(runs, n_boot=0).body
    assert f"{len(lines) - 2} of {len(lines) - 1} runs finished" in body


def _interval(lo, hi):
    return Interval(
        "gamma_c",
        0.5 * (lo + hi),
        lo,
        hi,
        False,
        False,
        np.nan,
        (0.4, 0.8),
        np.array([]),
        np.array([]),
    )


def test_a_verdict_needs_the_profile_and_the_bootstrap_to_agree():
    # the paper's 0.645 against [0.54, 0.62]: outside the profile set; the bootstrap decides
    iv = _interval(0.54, 0.62)
    assert judge(iv, (0.50, 0.63), 0.645)[0] == Verdict.DISAGREE
    assert judge(iv, (0.50, 0.66), 0.645)[0] == Verdict.INCONCLUSIVE
    assert judge(_interval(0.60, 0.70), (0.50, 0.66), 0.645)[0] == Verdict.AGREE
    assert judge(_interval(0.60, 0.70), (0.50, 0.64), 0.645)[0] == Verdict.INCONCLUSIVE
    verdict, why = judge(iv, (np.nan, np.nan), 0.645)  # no bootstrap: the profile alone, said
    assert verdict == Verdict.DISAGREE and "no bootstrap" in why
