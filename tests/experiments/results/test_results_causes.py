"""The causes section: the load split of snapshot runs and the cost of slide-hold-slide."""

import re
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis.errors import InputError
from analysis.laws import Interval
from analysis.runfile import FORMAT, SCHEMA_VERSION
from analysis.series import ForceSeries
from analysis.tails import gamma_sum_cv
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from experiments.comparison.claims import CAUSES, comparison
from experiments.comparison.families import ReportData
from experiments.comparison.run_points import RunPoint
from experiments.results import causes
from experiments.results.page import table_rows
from experiments.results.section import Section
from experiments.sweeps.layout import Status


@pytest.fixture(scope="module")
def onset_points(tmp_path_factory, tiny_scene):
    """One tiny-scene run, standing in for two packings of the snapshot sweep."""
    scene = load_scene(tiny_scene, ["output.snapshot_interval_s=0.2"])
    path = run_scene(scene, tmp_path_factory.mktemp("onset") / "r.h5")
    rec = {"scene": {"disks": {"packing_fraction": 0.7}}}
    return [
        RunPoint(causes.SPLIT_SWEEP, f"gamma0.7_r{r}", Status.OK, rec | {"seed": r}, path, 0.0)
        for r in (1, 2)
    ]


@pytest.fixture(scope="module")
def split(onset_points):
    return causes.split_runs(onset_points)


def test_split_table(split):
    (row,) = causes.split_rows(split)
    # gamma, 2 runs, 2 x 10 snapshots (0.2 s apart over ~2.1 s of drive)
    assert row[:3] == ["0.7", "2", "20"]
    plate, walls, outside = (float(c.split(" ± ")[0]) for c in row[3:6])
    # the shares are of the summed drag, so with the contact-torque term they sum to ~1
    # (that term is a lever of a/2 over r_T on the tangential contact forces: < 15 % here)
    assert abs(plate + walls + outside - 1) < 0.15
    assert 0 <= float(row[6]) <= 1


def test_split_table_round_trips_and_refuses_other_tables(split, tmp_path):
    path = tmp_path / "load_split.csv"
    split.write(path, "a test")
    back = causes.read_split(path)
    assert np.array_equal(back.seed, split.seed) and np.allclose(back.drag, split.drag, rtol=1e-5)
    assert path.read_text().startswith("# load split of a test")
    bad = tmp_path / "bad.csv"
    bad.write_text("gamma,mean\n0.6,1\n")
    with pytest.raises(InputError, match="no column"):
        causes.read_split(bad)


def test_network_sets_the_onset_of_spanning_beside_gamma_c():
    # a known logistic: half the snapshots span at 0.60 (analysis/test_percolation checks the
    # estimator's coverage; here the text must carry it and compare it with gamma_c)
    rng = np.random.default_rng(5)
    g = np.repeat(np.round(np.arange(0.50, 0.701, 0.02), 3), 5)
    n = np.full(g.size, 7)
    k = rng.binomial(n, 1 / (1 + np.exp(-(g - 0.60) / 0.02)))
    one = np.ones(g.size)
    split = causes.SplitRuns(
        g,
        np.tile(np.arange(5).astype(str), 11),
        n,
        k,
        1e-2 * one,
        0.8 * one,
        0.0 * one,
        0.2 * one,
        20 * one,
    )
    far = Interval("gamma_c", np.nan, 0.40, 0.52, True, False, 0.52, (0.4, 0.7), g, g)
    text, fig = causes.network(split, gamma_c=far, n_boot=0)
    lo, hi = map(float, re.search(r"γ_p [0-9.]+ \[([0-9.]+), ([0-9.]+)\]", text).groups())
    assert lo <= 0.60 <= hi and "do not overlap" in text and fig is not None


def test_section_without_snapshot_runs_says_so():
    assert "Not measured yet" in causes.section([]).body


def test_ageing_section_prices_the_paper_protocol():
    # 20 s slide + holds 0.3 + 3 + 30 + 300 s + 4 windows of 1 s at dt = 1 ms
    body = causes.ageing_section([]).body
    assert "Not measured yet in the paper cell" in body and "357300 steps" in body


def _shs(path, peak, held, noise=0.05, steady=1.0):
    """A slide-hold-slide result file: holds 0.3-300 s, forces in units of a 1 N steady <F>."""
    holds = [0.3, 3.0, 30.0, 300.0]
    lt = np.log10(np.asarray(holds))
    data = {
        "hold": holds,
        "peak": list(peak),
        "steady": steady,
        "steady_peak": 1.2,
        "noise": noise,
        "windows": 10,
        "window": 1.0,
        "slope": float(np.polyfit(lt, peak, 1)[0]),
        "stopped": 1.0,
        "held": list(held),
        "relaxation": float(np.polyfit(lt, held, 1)[0]),
        "scene_table": {"disks": {"packing_fraction": 0.754}},
    }
    path.write_text(__import__("json").dumps(data))
    return path


def test_a_flat_network_excludes_the_papers_relaxation(tmp_path):
    # limit case, rigid contacts: peaks and held forces equal to 1e-4 of <F> (noise 0.05);
    # the paper's mechanism predicts -0.18 x 3 decades = -0.54 <F>: > 10 noise away
    paths = [
        _shs(tmp_path / f"seed{k}.json", [1.2, 1.2001, 1.2, 1.2], [0.9, 0.9, 0.9001, 0.9])
        for k in (1, 2)
    ]
    sec = causes.ageing_section(paths)
    assert "**2 of 2 packings flat**" in sec.body
    # the holds' own spread (1e-4 <F>) is the paired yardstick: -0.54 <F> is excluded, and
    # also beyond 2 window-maxima noise (0.1 <F>)
    assert "is excluded in 2 of 2" in sec.body and "beyond 2 noise in 2 of 2" in sec.body
    # the fast drop before the first hold: stopped at 1.0 <F>, held 0.9 <F> after 0.3 s
    assert "(0.3 s) it falls by 0.10, 0.10 <F>" in sec.body
    assert "absent from the DEM" in sec.body and [s for s, _ in sec.figures] == ["ageing"]


def test_a_relaxing_network_is_not_called_flat(tmp_path):
    # the paper's mechanism planted: both fall 0.18 <F> per decade
    drop = 1 - 0.18 * np.log10(np.array([0.3, 3.0, 30.0, 300.0]) / 0.3)
    sec = causes.ageing_section([_shs(tmp_path / "r.json", 1.2 * drop, 0.9 * drop)])
    # the planted change is the paper's: neither yardstick can exclude it
    assert "**0 of 1 packings flat**" in sec.body and "is excluded in 0 of 1" in sec.body
    assert "beyond 2 noise in 0 of 1" in sec.body


def test_a_file_that_is_not_a_result_is_refused(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text("{}")
    with pytest.raises(InputError, match="x.json: not a slide-hold-slide result"):
        causes.ageing_section([bad])


class TestTailSection:
    def test_without_runs_says_so(self):
        s = causes.tail_section([])
        assert "Not measured yet" in s.body and s.causes == ()

    def test_one_packing_is_not_judged(self, onset_points):
        # the fixture's two runs share one packing: no interval, so no cause for the row
        s = causes.tail_section(onset_points)
        assert "Not judged" in s.body and s.causes == ()

    def test_exponential_contacts_are_called_exponential_and_their_sum_predicted(self, tmp_path):
        # 6 packings, each run 25 snapshots of n in {10, 12, 14} contacts whose drag
        # components are exponential: single contacts have excess CV 1 (pooled, ~660 values
        # above the mean: error ~1/sqrt(k) = 0.04, so 4/sqrt(k) is a 4-sigma tolerance), the
        # Gamma(n) prediction is exact at the counts written (~0.85), and the instantaneous
        # sums, ~150 totals, scatter about it by ~1/sqrt(60) = 0.13
        rng = np.random.default_rng(4)
        pts, counts = [], []
        for seed in range(6):
            n = rng.choice([10, 12, 14], 25)
            counts.append(n)
            path = tmp_path / f"s{seed}.h5"
            write_snapshots(path, n, rng)
            gauge = 1 + 0.3 * rng.normal(size=4000)
            pts.append(family_point("packing_onset", 0.6, seed, gauge, path))
        t = causes.contact_tail(pts, n_boot=100)
        assert t.runs == 6 and t.contacts == sum(c.sum() for c in counts)
        assert abs(t.single.estimate - 1) < 4 / np.sqrt(t.contacts / np.e)
        assert t.single.ci[0] < 1 < t.single.ci[1]
        assert t.gamma.estimate == pytest.approx(gamma_sum_cv(np.concatenate(counts)), rel=1e-12)
        assert abs(t.summed.estimate - t.gamma.estimate) < 4 * 0.13
        s = causes.tail_text(t)
        ((key, text),) = s.causes
        assert key == "light" and text.startswith("Cause measured")
        assert "consistent with exponential" in text and f"{t.gamma.estimate:.3f}" in text
        assert "few chain failures" in text and "not tested" in text
        assert "consistent with exponential (the interval holds 1)" in s.body

    def test_the_page_puts_a_measured_cause_in_the_tail_row(self):
        # Gaussian gauge forces: excess CV 0.756, a disagreeing "light" tail whose note takes
        # the cause a section measured, in place of the untested one
        rng = np.random.default_rng(0)
        pts = [
            family_point("packing_onset", g, s, force=1 + 0.3 * rng.normal(size=4000))
            for g in (0.56, 0.6, 0.64, 0.68)
            for s in range(3)
        ]
        measured = Section("T", "b", causes=(("light", "MEASURED CAUSE"),))
        (row,) = [r for r in table_rows([measured], pts) if r.quantity == "tail of P(F/<F>)"]
        assert row.verdict == "disagree" and row.note.endswith("MEASURED CAUSE")
        (plain,) = [r for r in table_rows([], pts) if r.quantity == "tail of P(F/<F>)"]
        assert plain.note.endswith(CAUSES["light"])
        with pytest.raises(InputError, match="unknown key"):
            comparison(ReportData(pts, None), {"nonsense": "x"})


def family_point(sweep, gamma, seed, force, path=Path("/nonexistent")):
    """A finished point of the packing family with a given gauge series (0.01 s samples)."""
    scene = {"disks": {"packing_fraction": float(gamma)}, "run": {"seed": int(seed)}}
    p = RunPoint(
        sweep,
        f"gamma{gamma:g}_r{seed}",
        Status.OK,
        {"scene": scene, "seed": seed, "summary": {"mean": 0.01, "std": 0.005}},
        path,
        0.0,
    )
    p._cache["series"] = ForceSeries(np.arange(force.size) * 0.01, force, 0.01)
    return p


def write_snapshots(path, counts, rng, tracer=50, r=0.18):
    """A run file holding only what the contact reader needs: the cell and the snapshots.

    Snapshot k (time k s) has ``counts[k]`` contacts on the tracer at (r, 0) m, their drag
    components (y) exponential with mean 0.02 N and a radial part, plus a disk-disk contact.
    """
    with h5py.File(path, "w") as h5:
        h5.attrs.update(format=FORMAT, schema_version=SCHEMA_VERSION)
        h5["cell/radius"] = np.full(tracer + 1, 0.004)
        snaps = h5.create_group("snapshots")
        snaps.attrs["count"] = len(counts)
        for k, n in enumerate(counts):
            g = snaps.create_group(f"{k:05d}")
            g.attrs["time"] = float(k)
            f = np.column_stack([rng.normal(0, 0.01, n), rng.exponential(0.02, n)])
            g["contact_body_a"] = np.concatenate([np.arange(n), [10]])
            g["contact_body_b"] = np.concatenate([np.full(n, tracer), [11]])
            g["contact_force"] = np.vstack([f, [[0.5, 0.5]]])
            g["contact_normal_force"] = np.concatenate([np.hypot(*f.T), [0.7]])
            pos = np.zeros((tracer + 1, 2))
            pos[tracer] = (r, 0.0)
            g["position"] = pos


class TestRunLengthTail:
    def test_a_stationary_exponential_force_has_the_same_tail_at_every_length(self):
        # i.i.d. exponential F over 120 cm: excess CV 1 in every 40 cm window and over the
        # whole run; a window holds ~5900 values above its mean (error 1/sqrt(k) = 0.013), so
        # the change with length is 0 within 0.05 and each CV is 1 within 4/sqrt(k)
        rng = np.random.default_rng(6)
        pts = []
        for seed, cm in ((0, 120), (1, 120), (2, 120), (3, 60)):
            n = 400 * cm
            p = family_point("long_runs", 0.754, seed, rng.exponential(0.02, n))
            t = np.arange(n) * 0.01
            p._cache["series"] = ForceSeries(t, p._cache["series"].force, cm / 100 / t[-1])
            pts.append(p)
        r = causes.run_length_tail(pts)
        assert r.ids == ("gamma0.754_r0", "gamma0.754_r1", "gamma0.754_r2")  # 60 cm: < 2 windows
        assert r.window_cm == 40 and r.gamma == 0.754 and r.drive_cm == pytest.approx(120)
        assert np.all(abs(r.whole - 1) < 4 / np.sqrt(48_000 / np.e))
        assert np.all(abs(r.windowed - 1) < 4 / np.sqrt(16_000 / np.e))
        d, h = r.change()
        assert abs(d) < 0.05 and 0 < h < 0.1
        assert causes.run_length_tail(pts[3:]) is None
        text = causes.tail_text(None, r).body
        assert "cannot be judged without the row's runs" in text and "+0.0" in text
