"""The page's packing family: which sweeps it takes, the paper's range, and what rests on it."""

from pathlib import Path

import numpy as np

from analysis.series import ForceSeries
from experiments.comparison.claims import comparison
from experiments.comparison.families import Onset, ReportData
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import Verdict
from experiments.results import onset
from experiments.results.page import claim_points, measure_with
from experiments.results.section import (
    GRID_GAMMA,
    PAPER_GAMMA,
    Section,
    in_paper_range,
    packing_family,
)
from experiments.sweeps.layout import Status

GRID = np.round(np.arange(0.40, 0.805, 0.02), 2)


def point(sweep, gamma, seed, mean=0.01, force=None, a=1.25):
    scene = {
        "disks": {"packing_fraction": float(gamma)},
        "run": {"seed": int(seed)},
        "tracer": {"diameter_cm": a},
    }
    p = RunPoint(
        sweep,
        f"gamma{gamma:g}_r{seed}",
        Status.OK,
        {"scene": scene, "seed": seed, "summary": {"mean": mean, "std": mean / 2}},
        Path("/nonexistent"),
        0.0,
    )
    if force is not None:
        p._cache["series"] = ForceSeries(np.arange(force.size) * 0.01, force, 0.01)
    return p


class TestPackingFamily:
    def test_the_onset_sweeps_are_the_family_and_the_old_sweep_only_a_fallback(self):
        old = [point("packing", g, 1) for g in (0.56, 0.60)]
        new = [point("packing_onset", g, 2) for g in GRID] + [point("packing_onset_topup", 0.5, 3)]
        pending = point("packing_mu", 0.6, 4)
        pending.status = Status.PENDING
        family, sweeps = packing_family(old + new + [pending])
        assert family == new and sweeps == ("packing_onset", "packing_onset_topup")
        assert packing_family(old) == (old, ("packing",))
        assert packing_family([pending]) == ([], ())

    def test_claims_use_the_papers_range_and_the_tracer_sweep_only(self):
        # the paper's 0.561 .. 0.761 (Sec. II) on the sweeps' 0.01 grid is 0.56 .. 0.76:
        # 0.56 is the grid's value for the paper's lowest, 0.78 lies beyond its highest
        assert PAPER_GAMMA == (0.561, 0.761) and GRID_GAMMA == (0.56, 0.76)
        pts = [point("packing_onset", g, 1) for g in (0.55, 0.56, 0.76, 0.78, 0.8)]
        assert [p.axis("disks.packing_fraction") for p in in_paper_range(pts)] == [0.56, 0.76]
        tracer = [point("tracer", 0.754, 5, a=a) for a in (0.744, 1.93)]
        assert claim_points(pts + tracer) == in_paper_range(pts) + tracer


class TestMeasureWith:
    def test_a_section_without_data_names_the_command_that_measures_it(self):
        empty = Section("T", "Sweep `x`: not run.\n\nNot measured: no run.")
        body = measure_with(empty, ("tracer",)).body
        assert body.endswith(
            "Measure it with `dragcell sweep scenes/sweeps/tracer.toml --out RUNS/tracer "
            "--workers 2`."
        )
        done = Section("T", "p = 0.9, 95 % [0.8, 1.0]")
        told = Section("T", "Not measured yet: run `dragcell rate-study ...`.")
        assert measure_with(done, ("tracer",)) is done and measure_with(told, ("x",)) is told


def square_runs(x, seeds=4, noise=0.03, gamma_c=0.5):
    """<F^2> = K_seed r^x exactly, times a lognormal run scatter: a constant force per run."""
    rng = np.random.default_rng(1)
    k = np.exp(0.3 * rng.standard_normal(seeds))
    out = []
    for g in np.round(np.arange(0.56, 0.765, 0.02), 2):
        r = (g - gamma_c) / gamma_c
        for s in range(seeds):
            ms = 1e-4 * k[s] * r**x * np.exp(noise * rng.standard_normal())
            out.append(point("packing_onset", g, s, force=np.full(100, np.sqrt(ms))))
    return out


def square_row(points, onset_ref):
    rows = {r.quantity: r for r in comparison(ReportData(points, onset_ref))}
    return rows


class TestMeanSquareWithTheOnset:
    """The <F^2> row takes r from the onset decided with the packings as blocks."""

    def test_the_exponent_is_recovered_and_judged_against_the_onsets_two_beta(self):
        runs = square_runs(3.06)
        agree = square_row(runs, Onset(0.5, 1.53, (1.45, 1.61), "", "the onset section"))
        row = agree["exponent of <F²> ~ r^x"]
        # 4 packings x 11 gamma with 3 % run scatter: the blocked slope's 95 % half-width is
        # ~0.03 on an exact 3.06, inside the band of 2 beta = 3.06 +- 0.16
        lo, hi = (float(v) for v in row.dem.split("[")[1].split("]")[0].split(", "))
        assert lo < 3.06 < hi and hi - lo < 0.2
        assert row.verdict == Verdict.AGREE
        assert np.isnan(row.p_value)  # an agreement rejects no null: outside Holm's family
        far = square_row(runs, Onset(0.5, 2.0, (1.95, 2.05), "", "the onset section"))
        # 3.06 against 4.0 +- 0.1: ~18 combined standard errors apart
        assert far["exponent of <F²> ~ r^x"].verdict == Verdict.DISAGREE
        assert far["exponent of <F²> ~ r^x"].p_value < 1e-6
        # the superseded replica-mean fit of gamma_c is not made, nor shown
        assert ReportData(runs, Onset(0.5, 2.0, (1.9, 2.1), "", "x")).gamma_fit is None
        assert agree["critical packing fraction γ_c"].verdict == Verdict.NOT_MEASURED
        assert (
            "decided with the packings as blocks in" in agree["critical packing fraction γ_c"].note
        )

    def test_without_a_decided_onset_r_is_not_formed(self):
        ref = Onset(np.nan, np.nan, (np.nan, np.nan), "no decided onset (inconclusive)", "o")
        rows = square_row(square_runs(3.0), ref)
        for q in ("exponent of <F²> ~ r^x", "product form F = f1(a) f2(ω) f3(r)"):
            assert rows[q].verdict == Verdict.NOT_MEASURED
            assert "no decided onset" in rows[q].note


class TestReference:
    def test_too_few_packing_fractions_give_no_onset_to_take_r_from(self):
        pts = [point("packing_onset", g, s, 0.02) for g in (0.6, 0.7, 0.75) for s in range(3)]
        ref = onset.reference(pts)
        assert np.isnan(ref.gamma_c) and "needs >= 7 packing fractions" in ref.problem
        assert onset.reference([point("tracer", 0.754, 1)]) is None
