import ast
import csv
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from analysis.runfile import write_series
from analysis.series import ForceSeries
from dem_cell.scene import load_scene
from experiments.comparison.paper import PAPER, PAPER_RATE_PER_DECADE
from experiments.results import rate as rr

RADIUS = 0.1795  # tracer radius of the paper cell [m]
QS = (1e-3, 2.5e-3, 5e-3, 1e-2)  # the rates the law is fitted on [Hz]
FAST = (2e-2, 4e-2)


def stored(rate: float, seed: int, mu: float = 0.3) -> dict:
    """The parameters a rate-study run file stores: its full scene table (the paper cell)."""
    keys = [f"drive.frequency_hz={rate!r}", f"run.seed={seed}", f"friction.substrate={mu!r}"]
    return {"scene": load_scene("paper", keys).table}


def write_study(root: Path, growth: float, *, fast=True, seeds=6, jump=1.5, noise=0.01, seed=0):
    """A rate study on disk: <F>(f, s) = F_s (1 + growth log10(f / 1 mHz)) in the range.

    Each run: 14 cm of drive sampled every 0.09 mm, the first 2 cm a start-up at a force
    that grows with the rate (so a transient left in would fake a growth); then gamma noise
    of mean 1 (cv 0.5) on the run's level, which carries its own 1 % run-to-run scatter.
    With ``fast``, rates above 10 mHz jump by ``jump`` and a reference-gauge family sits at
    3x.  Returns {(label, seed): post-transient forces} for independent checks.
    """
    rng = np.random.default_rng(seed)
    level = 0.1 * np.exp(rng.normal(0, 0.2, seeds))  # the packing spread, ~20 %
    kept = {}
    families = [(f"f{1e3 * f:g}mHz", f) for f in (*QS, *(FAST if fast else ()))]
    families += [("f1mHz_reference_gauge", 1e-3)] if fast else []
    for label, f in families:
        factor = 3.0 if "reference" in label else jump if f > 1e-2 else 1.0
        v = 2 * math.pi * f * RADIUS
        t = np.arange(1, 1557) * 9e-5 / v
        for s in range(seeds):
            mean = level[s] * factor * (1 + growth * math.log10(f / 1e-3))
            mean *= 1 + rng.normal(0, noise)
            force = mean * rng.gamma(4.0, 0.25, t.size)
            start = v * t <= 0.02
            force[start] = 10 * level[s] * f / 1e-3
            write_series(
                root / "points" / f"{label}_seed{s + 1}.h5",
                ForceSeries(t, force, v, source="dem", parameters=stored(f, s + 1)),
            )
            kept[label, s + 1] = force[~start]
    return kept


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    out = {}
    # only "ten" carries the faster rates and the gauge check (file writes dominate the time)
    for name, g in (("flat", 0.0), ("ten", 0.10), ("paper", 0.177), ("law", None)):
        root = tmp_path_factory.mktemp(name)
        if g is None:
            write_exact_law(root)
        else:
            out[name + "_kept"] = write_study(root, g, fast=name == "ten")
        out[name] = root
    return out


def write_exact_law(root: Path):
    """Runs whose means follow the paper's f2 exactly (constant force after the start-up)."""
    a, b = PAPER["f2"]
    for f in QS:
        v = 2 * math.pi * f * RADIUS
        t = np.arange(1, 1557) * 9e-5 / v
        for s, scale in enumerate((0.005, 0.007, 0.006)):
            force = np.full(t.size, scale * (a + b * math.log10(f)))
            force[v * t <= 0.02] = 0.0
            write_series(
                root / "points" / f"f{1e3 * f:g}mHz_seed{s + 1}.h5",
                ForceSeries(t, force, v, source="dem", parameters=stored(f, s + 1)),
            )


class TestReadRateMeans:
    def test_means_are_those_of_the_samples_past_the_transient(self, studies):
        # the truth is the mean of the forces the writer put after 2 cm, computed here
        m = rr.read_rate_means(studies["ten"])
        assert m.rates == pytest.approx([*QS, *FAST], rel=1e-12)
        kept = studies["ten_kept"]
        for i, f in enumerate(m.rates):
            truth = [kept[f"f{1e3 * f:g}mHz", s].mean() for s in m.seeds]
            assert m.mean[i] == pytest.approx(truth, rel=1e-12)
        assert m.seeds == (1, 2, 3, 4, 5, 6) and m.mu_b == 0.3

    def test_the_transient_is_the_rate_studys(self):
        # the rate study is read as text, as when importing it built the pymunk layer (~10 s)
        src = Path(rr.__file__).parents[1] / "studies" / "rate.py"
        for node in ast.parse(src.read_text()).body:
            if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Tuple):
                names = [n.id for n in node.targets[0].elts]
                if "TRANSIENT_CM" in names:
                    value = ast.literal_eval(node.value)[names.index("TRANSIENT_CM")]
        assert rr.TRANSIENT_M == pytest.approx(value / 100, rel=1e-12)


class TestGrowthPerDecade:
    def test_an_exact_logarithmic_law_gives_its_relative_slope_at_the_reference(self, studies):
        # y_s = f2(f)/f2(1 mHz) is linear in log10 f with slope b / f2(1 mHz) on every packing
        g = rr.growth_per_decade(rr.read_rate_means(studies["law"]))
        a, b = PAPER["f2"]
        assert g.growth == pytest.approx(b / (a + b * math.log10(1e-3)), rel=1e-9)
        assert g.growth == pytest.approx(rr.paper_growth(1e-3), rel=1e-9)
        assert g.se < 1e-9

    @pytest.mark.parametrize("name, truth", [("flat", 0.0), ("ten", 0.10), ("paper", 0.177)])
    def test_a_known_growth_is_inside_its_interval(self, studies, name, truth):
        # per run 1 % level scatter and 1.4 % sampling noise (cv 0.5 over 1331 samples): each
        # packing's slope has se ~0.023, six packings ~0.01, a t interval of ~+-0.025; in
        # "ten" the 1.5x jump above 10 mHz and the 3x gauge check would move it far if included
        g = rr.growth_per_decade(rr.read_rate_means(studies[name]))
        assert g.ci[0] <= truth <= g.ci[1]
        assert g.ci[1] - g.ci[0] < 0.12
        assert g.rates == pytest.approx(QS, rel=1e-12) and len(g.seeds) == 6

    def test_every_rate_sees_the_jump_beyond_the_range(self, studies):
        # the negative control of the test above: fitted to 40 mHz, the 1.5x jump is a growth
        # (OLS over log10 f of 1.0-1.1 up to 10 mHz and ~1.7 at 20-40 mHz: ~0.45 per decade)
        g = rr.growth_per_decade(rr.read_rate_means(studies["ten"]), top_hz=0.04)
        assert g.ci[0] > 0.25


class TestSection:
    @pytest.mark.parametrize(
        "name, verdict", [("flat", "disagree"), ("ten", "disagree"), ("paper", "agree")]
    )
    def test_verdict_is_the_paper_value_inside_the_interval(self, studies, name, verdict):
        sec = rr.section(studies[name])
        row, peak = sec.rows
        assert row.verdict == verdict
        # iid noise has no resolved releases (1-2 samples): the peak law is not judged
        assert peak.verdict == "inconclusive" and peak.dem.endswith("not judged")
        g = rr.growth_per_decade(rr.read_rate_means(studies[name]))
        assert f"|growth| < {g.bound:.3f}" in row.dem
        assert f"{PAPER_RATE_PER_DECADE:.2f}" in row.paper

    def test_the_paper_law_is_said_to_be_carried_past_its_rates(self, studies):
        # the fitted rates 1-10 mHz against the paper's top 0.867 mHz (Sec. III.A):
        # log10(1 / 0.867) = 0.06 and log10(10 / 0.867) = 1.06 decades above it
        assert "rates lie 0.06-1.06 decades above it" in rr.section(studies["flat"]).body

    def test_missing_or_thin_studies_are_not_measured(self, tmp_path, studies):
        for root in (tmp_path / "nowhere", tmp_path):
            sec = rr.section(root)
            assert [r.verdict for r in sec.rows] == ["not measured"] and not sec.figures
        for label in ("f5mHz", "f10mHz"):  # two rates left in the range: no law
            (tmp_path / "thin" / "points").mkdir(parents=True, exist_ok=True)
            for run in (studies["flat"] / "points").glob(f"{label}_seed*.h5"):
                (tmp_path / "thin" / "points" / run.name).symlink_to(run)
        assert rr.section(tmp_path / "thin").rows[0].verdict == "not measured"

    def test_cross_check_against_rate_csv(self, studies, tmp_path):
        m = rr.read_rate_means(studies["ten"])
        path = studies["ten"] / "rate.csv"
        for scale, word in ((1.0, "agree"), (1.01, "differ")):
            with open(path, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["label", "mean"])
                w.writerows(
                    [f"f{1e3 * f:g}mHz", scale * row.mean()]
                    for f, row in zip(m.rates, m.mean, strict=True)
                )
            assert word in rr.section(studies["ten"]).body.split("Cross-check")[1]
        path.unlink()

    def test_figure_has_units_a_title_and_its_legend_off_the_axes(self, studies):
        ((name, fig),) = rr.section(studies["ten"]).figures
        assert name == "rate_law"
        FigureCanvasAgg(fig).draw()
        ax = fig.axes[0]
        assert ax.get_title() and "[mHz]" in ax.get_xlabel() and "[gf]" in ax.get_ylabel()
        box, legend = ax.get_window_extent(), ax.get_legend().get_window_extent()
        assert not box.overlaps(legend)


def write_sawtooth_study(root: Path, k_true: float, seeds: int = 3, exponent: float = 1.0):
    """A rate study whose releases fall at K(v) = k_true (v / v_1mHz)^(exponent - 1) N/m of
    drive over 8-15 samples (rises ten times slower), sampled every 0.09 mm: the peak release
    rate is K v, so peak ~ v^exponent and, at exponent 1, k_eff = k_true at every rate."""
    v1 = 2 * math.pi * 1e-3 * RADIUS
    for f in QS:
        v = 2 * math.pi * f * RADIUS
        k = k_true * (v / v1) ** (exponent - 1)
        dx = 9e-5
        for s in range(seeds):
            rng = np.random.default_rng([s, int(1e6 * f)])
            steps = []
            while len(steps) < 1800:
                n = int(rng.integers(8, 16))
                steps += [0.1 * k * dx] * (10 * n) + [-k * dx] * n
            force = 0.1 + np.cumsum(steps[:1800])
            t = np.arange(1, 1801) * dx / v
            write_series(
                root / "points" / f"f{1e3 * f:g}mHz_seed{s + 1}.h5",
                ForceSeries(t, force, v, source="dem", parameters=stored(f, s + 1)),
            )


class TestPeakLaw:
    def test_a_quasi_static_sawtooth_gives_linear_growth_and_its_release_slope(self, tmp_path):
        # truth: every release falls at 40 N/m of drive, so peak = 40 v exactly (up to a
        # ramp's end samples, 2 % as in the paper-cell observables' test): e = 1, k_eff = 40
        write_sawtooth_study(tmp_path, 40.0)
        law = rr.peak_law(rr.read_rate_means(tmp_path))
        assert law.exponent.slope == pytest.approx(1.0, abs=0.02)
        assert law.k_eff.slope == pytest.approx(40.0, rel=0.02)
        np.testing.assert_allclose(law.ratio, 40.0, rtol=0.02)
        row = rr.section(tmp_path).rows[1]
        assert row.verdict == "agree" and "k_eff (slope) = " in row.dem

    def test_a_peak_growing_faster_than_v_disagrees(self, tmp_path):
        # planted: K ~ v^0.3, so peak ~ v^1.3; the four rates span a decade
        write_sawtooth_study(tmp_path, 40.0, exponent=1.3)
        row = rr.section(tmp_path).rows[1]
        assert row.verdict == "disagree" and row.null == "e = 1", row.dem
